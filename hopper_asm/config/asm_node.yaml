# Parameters of the ASM controller node (hopper_asm/asm_node.py); one source of truth.
hopper_asm:
  ros__parameters:
    sigma: 150.0                  # Sec. 4.2: std of eps(t); the paper's best of 50/100/150/200
    noise_gain: 1.3               # Eq. 12: eps ~ N(0, (noise_gain * sigma)^2), the paper's unit of sigma:
                                  # Fig. 8's band 1.3-1.7 (config/noise_scale.yaml), 1.3 by Fig. 9 on
                                  # tuning seeds, checked on held-out seeds (docs/identification.md)
    k: 1.0                        # Eq. 14: A = k / d
    attractors_rad_s: [27.5, 42.5]  # Eq. 13: U = (w - 27.5)^2 (w - 42.5)^2
    initial: "first"              # Sec. 4.2: "omega(t) starts from the bottom of the first attractor"
    noise_model: "held"           # held (eps sampled each control period) | white (README)
    activity: "k_over_d"          # k_over_d (Eq. 14) | progress | bearing (Sec. 5; docs/paper.md)
                                  # | constant (the control: no sensing; docs/guidance.md)
    d_floor_m: 0.001              # Sec. 4.1: small constant guarding A against d = 0
    seed: 0                       # noise seed (run_demo derives it from sigma and trial)
    progress_v_ref_m_s: 0.01      # activity 'progress': approach speed giving A = k
    progress_tau_s: 2.0           # activity 'progress': low-pass of the approach speed
    progress_a_min: 0.05          # activity 'progress': floor of A / k
    bearing_a_min: 0.05           # activity 'bearing', [0, 1]: A / k facing away (1: A = k, no bearing)
    # activity 'bearing', [-pi, pi] rad each: every attractor's direction of travel from the
    # body's +x (one value: all); the default body's slow and fast gaits (hopper-bearing gaits)
    bearing_heading_offset_rad: [-0.852, 2.553]
    constant_a: 0.0               # activity 'constant': A held at this value; 0 = k / d of the
                                  # first reading (the start's: 1 / |(1, 1)| = 0.707 by default)
    # control_dt_s (the first step's period; later ones from the stamps) and the command
    # limits (command_min_rad_s / command_max_rad_s, the sent commands are clipped to) are
    # the simulator's: control_dt_s, omega_min_rad_s / omega_max_rad_s in
    # hopper_sim/config/sim_node.yaml (contract.ASM_FROM_SIM); --params may still set them
    # for the ASM alone (asm: {command_max_rad_s: ...}).
