# The body identification against the paper's outcome (hopper-goal-search,
# hopper_sim.science.goal).
# The unknowns are the values the paper leaves open (config/robot.yaml says what each is);
# the objective is Fig. 9's shape on the TUNING seeds (hopper_sim.analysis.goal_score);
# Sec. 3.2's statements are constraints. The HELD-OUT seeds are fixed here, before any
# search, and never run by it: they are the check.

search:
  motor_mass_kg: [0.020, 0.060]                # a small DC motor and its mount (M kept: the foot takes the rest)
  beam_linear_density_kg_per_m: [0.12, 0.26]   # 1.5-3 mm aluminium strip, 30 mm wide
  joint_damping_n_m_s_per_rad: [0.015, 0.06]   # lightly damped metal beam
  rotor_offset_y_m: [-0.08, -0.02]             # "one rotating object on the right side" (Sec. 3.2)
  l_o_direction_rad: [3.1416, 3.74]            # Fig. 2b not legible: l_o from horizontal-back to 34 deg below
  rotor_shaft_tilt_rad: [0.0, 1.5708]          # Fig. 2 does not show the shaft: across the beam's plane (0) to along it
  facing: [0.0, 1.0]                           # "facing in the positive x direction" (Sec. 4.1): below 0.5 the
                                               # foot's +x (forefoot side) faces +x, above it the beam's side does (pi)

# Where the search starts: the calibrated body (Sec. 3.2 alone; results/calibration/best.yaml).
start:
  motor_mass_kg: 0.0409
  beam_linear_density_kg_per_m: 0.2136
  joint_damping_n_m_s_per_rad: 0.043
  rotor_offset_y_m: -0.0303
  l_o_direction_rad: 3.5573
  rotor_shaft_tilt_rad: 0.0
  facing: 0.25

# Noise seeds: hopper_sim.launch.campaign.trial_seed(sigma, trial) of these trial
# numbers. Held-out: the paper's campaign (20 trials per sigma, trials 0-19), which
# `hopper-demo --experiment noise-sweep --trials 20` runs through the graph.
seeds:
  tuning_trials: [1000, 1001, 1002, 1003]
  held_out_trials: [0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15, 16, 17, 18, 19]
sigmas: [50.0, 100.0, 150.0, 200.0, 250.0, 300.0, 400.0]  # Sec. 4.2's four and past them
# A trial lasts common/paper.py's TRIAL_DURATION_S (Sec. 4.1) unless given here as duration_s:.

# Sec. 3.2's statements as constraints, scored on the nominal body by the calibration's
# penalties (config/calibration.yaml's targets, without its turning targets: the outcome
# is what now decides the turning). A candidate above the gate is not swept.
# The slow and fast runs are at the ASM's attractors (asm_node.yaml attractors_rad_s).
statements:
  still_rad_s: 10.0
  duration_s: 10.0                             # Sec. 3.2: 10 s runs, statistics over t = 5..10 s
  gate: 2.0
  weight: 0.2                                  # objective = goal score + weight * statements

score:
  control: true                                # each trial's control beside it (A held at k/d0, no
                                               # sensing: docs/guidance.md); the advantage printed
  margin_m: 0.02                               # sigma 150 below 50 and 100 by at least this
  switches_200: 20.0                           # "alternates often" at sigma 200 (Fig. 8d)

optimizer:
  population: 8
  sigma0: 0.25
