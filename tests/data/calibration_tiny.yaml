# A calibration small enough for a test: the nominal body, the three robust probes only.
search:
  motor_mass_kg: [0.035, 0.045]
  joint_damping_n_m_s_per_rad: [0.03, 0.045]
start:
  motor_mass_kg: 0.040
  joint_damping_n_m_s_per_rad: 0.038
readings:
  body_without_rotor: {}
probes:
  still: [15.0]
  slow_neighbours: []
  fast_neighbours: []
duration_s: 10.0
perturbations:
  nominal: {}
targets:
  still_max_speed_m_s: 0.0005
  slow_speed_m_s: [0.001, 0.010]
  slow_min_sigma_theta_rad: 0.4
  slow_min_turn_rad_s: 0.0175
  fast_speed_ratio: 3.0
  fast_max_sigma_theta_rad: 0.3
  fast_min_turn_radius_m: 1.4
optimizer:
  population: 4
  sigma0: 0.25
