# Calibration of the assumed body parameters against the paper's behavioural bands
# (Sec. 3.2, Figs. 4-6). Read by hopper_sim.calibrate; the result is written back by hand
# into config/robot.yaml (with the calibration run cited there).

# Parameters searched and their physically sensible ranges (see config/robot.yaml for
# what each is and why the range: aluminium strip beam, bar foot, lightly damped joints,
# a motor mounted behind the tip).
# First pass (32 Sobol samples over the wide ranges in the comments) found: l_o pointing
# more than ~0.6 rad below horizontal lets the motor fold onto the ground at rest; a foot
# lighter than ~0.1 kg/m walks below 20 rad/s. This is the second, narrowed pass.
search:
  beam_linear_density_kg_per_m: [0.12, 0.26]   # wide: 0.10-0.30 (1.2-3.7 mm aluminium strip)
  foot_linear_density_kg_per_m: [0.12, 0.20]   # wide: 0.06-0.20; the motor gets what is left of M
  joint_damping_n_m_s_per_rad: [0.015, 0.06]   # wide: 0.005-0.06 (lightly damped metal beam)
  rotor_offset_y_m: [-0.08, -0.02]             # wide: -0.06 to -0.01 ("one rotating object on the right")
  l_o_direction_rad: [3.1416, 3.74]            # wide: 3.14-4.2 (l_o from horizontal-back to down-back)

# Probe frequencies (rad/s) of each band. Sec. 3.2: below ~20 the robot barely moves;
# 20-35 slow and changing direction, z-heavy tip; 35-50 faster and straight, x/y-heavy
# tip; above ~50 unstable "after a particular period of time".
bands:
  still: [10.0, 15.0]
  low: [22.5, 27.5, 32.5]
  high: [37.5, 42.5, 47.5]
  unstable: [55.0, 60.0]

# What each band must show (our numbers for the paper's words; Fig. 6 gives no scale we
# can read, so these are the targets of the reading, stated in the README).
targets:
  still_max_speed_m_s: 0.001       # "barely move": under 1 mm/s
  low_speed_m_s: [0.0005, 0.005]   # "low travelling speed": 0.5-5 mm/s
  low_min_sigma_theta_rad: 0.5     # "change direction": scattered direction of travel (Fig. 6b)
  low_min_turn_rad_s: 0.0175       # ... and a heading that turns, at least ~1 deg/s
  high_speed_ratio: 2.0            # "higher travelling speed": at least 2x the low band
  high_max_turn_rad_s: 0.05        # "keep going in the same direction": under ~3 deg/s
  high_max_sigma_theta_rad: 0.3

duration_s: 10.0                   # Sec. 3.2: 10 s runs, statistics over t = 5..10 s
