# Parameters of the recorder / live analysis node (hopper_sim/nodes/recorder_node.py).
hopper_recorder:
  ros__parameters:
    bag_path: "bags/recording"     # bag directory (run_demo passes the trial's); must not hold a bag
    topics: []                     # topic names; [] = the graph's contract topics (README)
    record_all: false              # with topics []: every topic on the domain (ros2 bag -a)
    topics_regex: ".*"             # and/or a regex the topic name must match
    exclude_regex: ""              # topics matching this are not recorded ("" = none)
    compression: "zstd"            # zstd | none (MCAP chunk compression)
    flush_period_s: 1.0            # wall seconds between chunk flushes (lost at most on SIGKILL)
    max_bag_size_bytes: 0          # split into <name>_<i>.mcap above this size (0 = never)
    max_bag_duration_s: 0.0        # split after this much (sim) time per file (0 = never)
    discovery_period_s: 0.2        # wall seconds between looks for new topics
    publish_metrics: true          # publish /hopper/trial_metrics (live analysis)
    custom_data: []                # "key=value" entries (as ros2 bag record --custom-data) into
                                   # metadata.yaml custom_data (run_demo: sigma, seed ...)
