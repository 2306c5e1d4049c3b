"""Parameter specifications of the recorder node (values: config/recorder_node.yaml)."""

from hopper_sim.param_spec import Spec

RECORDER_SPECS = [
    Spec("bag_path", str),
    Spec("topics", str),
    Spec("topics_regex", str),
    Spec("exclude_regex", str),
    Spec("compression", str, choices=("zstd", "none")),
    Spec("flush_period_s", float, 0.01, 60.0, unit="s"),
    Spec("max_bag_size_bytes", int, 0, 2**50, unit="bytes"),
    Spec("max_bag_duration_s", float, 0.0, 1e7, unit="s"),
    Spec("discovery_period_s", float, 0.01, 60.0, unit="s"),
    Spec("publish_metrics", bool),
    Spec("custom_data", str),
]
