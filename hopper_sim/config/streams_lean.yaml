# `hopper-demo --streams lean`: the simulator publishes what the noise sweep's analysis
# (Figs. 8-10, summary.csv) needs and no more; a `--params` file of the same shape, read
# before yours (yours wins). The trajectories are the same as with the full streams (the
# tip sample and the viewers' topics only read the body): same seeds, same summaries.
# Measured (docs/performance.md "Lean streams"): about half the messages, 1/8 of the bytes.
sim:
  tip_rate_hz: 20.0      # one tip sample per control period (full: 100 Hz, for Fig. 4's FFT)
  state_rate_hz: 0.0     # no /joint_states and /tf (the robot is not drawn, the pose is kept)
  marker_rate_hz: 0.0    # no /hopper/markers
