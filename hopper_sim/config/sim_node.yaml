# Parameters of the simulator node (hopper_sim/nodes/sim_node.py); one source of truth.
hopper_sim:
  ros__parameters:
    model_file: ""              # robot YAML; "" = hopper_sim/config/robot.yaml (Tables 1-2)
    goal_x_m: 1.0               # Sec. 4.1: goal at (x = 1, y = 1)
    goal_y_m: 1.0
    duration_s: 250.0           # Sec. 4.1: simulation time 250 s
    control_dt_s: 0.05          # Sec. 4.1: Simmechanics' average sample time ~0.05 s
                                # (the ASM's first period too: contract.ASM_FROM_SIM)
    physics_dt_s: 0.0005        # stable for k_z = 1e5 N/m with this foot (docs/paper.md, "The physics step")
    physics_step: "native"      # native | python: the springs and Eqs. 2-7 inside PyBullet's step
                                # (a plugin, ~2.5x faster) or in Python; bit-identical trajectories
    tip_rate_hz: 100.0          # tip state, >= 100 Hz; Nyquist 50 Hz (314 rad/s) is far above
                                # the tip's dominant frequencies (omega <= 100 rad/s)
    state_rate_hz: 50.0         # /joint_states and /tf (sim time): 50 Hz resolves the rotor up to
                                # omega_max (Nyquist 25 Hz = 157 rad/s) and plays smoothly at
                                # real time; a whole divisor of tip_rate_hz; 0 = not published
    marker_rate_hz: 25.0        # body markers for viewers (sim time)
    gravity_ramp_s: 4.0         # before t = 0, rotor off: gravity ramped 0 -> g (quasi-static settle)
    settle_s: 2.0               # then held at full g before t = 0
    mode: "lockstep"            # lockstep | realtime
    real_time_factor: 1.0       # realtime mode: sim seconds per wall second
    omega_min_rad_s: 0.0        # commands outside [min, max] are rejected (counted, logged)
    omega_max_rad_s: 100.0      # about 2x the paper's unstable range (> 50 rad/s)
                                # (the ASM clips its commands to [min, max])
    command_timeout_s: 0.5      # realtime mode: watchdog, rotor stops without fresh commands
    controller_node: ""         # the only controller whose commands apply (run_demo sets
                                # the one it started); "" = the first that answers, pinned
    wait_for_nodes: []          # start once node wait_for_nodes[i] subscribes to
    wait_for_topics: []         # wait_for_topics[i] ("*": every topic published in the graph)
    startup_timeout_s: 60.0     # give up when the graph is not complete by then
    recorder_max_lag_s: 2.0     # lockstep: hold the trial while the recorder's live metrics (the
                                # last reading it took) are more than this behind, sim s: its
                                # backlog stays within the middleware's queues (a reader holds
                                # 5,000 samples, the streams' writers 1,000); 0 = never hold
    timing_file: ""             # YAML timing report written at the end ("" = none): wall
                                # time in physics, publishing, waiting; round-trip percentiles
