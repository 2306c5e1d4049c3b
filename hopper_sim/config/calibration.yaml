# Calibration of the body values the paper does not give, against its behaviour
# statements (Sec. 3.2, Figs. 4-6), read by hopper-calibrate
# (hopper_sim.science.calibration). The result is written
# back by hand into config/robot.yaml, citing the run (results/calibration/).

# Values searched, with their physically sensible ranges (config/robot.yaml says what each
# is). The motor's mass is searched directly: with Table 1's M fixed, the foot takes what
# the beam and the motor leave (foot_linear_density = (M - beam - motor) / foot length).
# It decides the slow attractor: there the foot sits at its lift-off threshold,
# and 0.057 / 0.049 / 0.040 / 0.031 kg gave 0.04 / 0.15 / 3.7 / 24.8 mm/s there.
search:
  motor_mass_kg: [0.015, 0.060]                # a small DC motor and its mount
  beam_linear_density_kg_per_m: [0.12, 0.26]   # 1.5-3 mm aluminium strip, 30 mm wide
  joint_damping_n_m_s_per_rad: [0.015, 0.06]   # lightly damped metal beam
  rotor_offset_y_m: [-0.08, -0.02]             # "one rotating object on the right side"
  l_o_direction_rad: [3.1416, 3.74]            # l_o from horizontal-back to 34 deg below

# Where the search starts (inside the ranges above).
start:
  motor_mass_kg: 0.040
  beam_linear_density_kg_per_m: 0.192
  joint_damping_n_m_s_per_rad: 0.038
  rotor_offset_y_m: -0.055
  l_o_direction_rad: 3.561

# Discrete readings of the paper, each calibrated by its own run (--reading NAME):
# values fixed for that reading; "continue" for l_o_direction_rad = the last segment's
# direction (l_o continuing the beam), "M" for motor_mass_kg = Table 1's M; a fixed value
# leaves the search.
readings:
  body_without_rotor: {}                       # M = foot + beam + motor (the default)
  body_with_rotor: {body_mass_kg: 0.301}       # M includes the rotating object m = 0.030
  l_o_continues_segment: {l_o_direction_rad: continue}
  motor_alone: {motor_mass_kg: M}              # M is the motor alone (foot and beam extra)

# Probe frequencies (rad/s). The ASM's attractors (Eq. 13: asm_node.yaml's
# attractors_rad_s, the probes' slow and fast) are scored under every perturbation below;
# their neighbours and the still band are scored on the nominal body.
probes:
  still: [10.0, 15.0]
  slow_neighbours: [25.0, 30.0]
  fast_neighbours: [40.0, 45.0]
duration_s: 10.0                  # Sec. 3.2: 10 s runs, statistics over t = 5..10 s
# The attractors run longer: their heading rate is fitted over t >= 10 s of these runs
# (from 20 s on; shorter runs keep the 5 s window's). A fast run acts over tens of
# seconds, and a 5 s figure of a scattered slow gait is one sample of its wobble.
attractor_duration_s: 40.0

# Robustness: a candidate's attractor score is the worst over these variants (a body
# that shows the gaits only at one exact motor mass is a knife edge, not a robot).
perturbations:
  nominal: {}
  motor_plus_10pc: {motor_scale: 1.1}
  motor_minus_10pc: {motor_scale: 0.9}
  damping_x0.7: {damping_scale: 0.7}
  damping_x1.3: {damping_scale: 1.3}
  rotor_start_half_turn: {rotor_start_angle_rad: 3.1416}

# Our numbers for the paper's words (Fig. 6 gives no scale we can read).
targets:
  still_max_speed_m_s: 0.0005        # "barely move" at <= 15 rad/s: under 0.5 mm/s
  slow_speed_m_s: [0.001, 0.010]     # "low travelling speed": 1-10 mm/s
  slow_min_sigma_theta_rad: 0.4      # "changing its direction": scattered travel (Fig. 6b)
  slow_min_turn_rad_s: 0.035         # ... and a heading that turns, >= 2 deg/s: Fig. 8a's
                                     # arrows, 50 s apart, point different ways at sigma 50
                                     # (2 deg/s turns the heading 100 deg in 50 s)
  fast_speed_ratio: 3.0              # "higher travelling speed": >= 3x the slow attractor
  fast_max_sigma_theta_rad: 0.3      # "keep going in the same direction"
  fast_min_turn_radius_m: 1.4        # ... a heading that holds: the arc it walks (speed /
                                     # long-run turn rate) no tighter than the 1.4 m start
                                     # distance, so a fast run can carry it to the goal

# CMA-ES (cmaes) over the ranges scaled to [0, 1].
optimizer:
  population: 10
  sigma0: 0.25
