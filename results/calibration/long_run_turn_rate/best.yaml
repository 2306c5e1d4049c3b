body_mass_kg: 0.331
beam_linear_density_kg_per_m: 0.2356
foot_linear_density_kg_per_m: 0.1746
joint_damping_n_m_s_per_rad: 0.0375
rotor_offset_y_m: -0.0476
l_o_direction_rad: 3.4538
search_values:
  motor_mass_kg: 0.0417153
  beam_linear_density_kg_per_m: 0.235584
  joint_damping_n_m_s_per_rad: 0.0375308
  rotor_offset_y_m: -0.0475745
  l_o_direction_rad: 3.45384
motor_mass_kg (derived): 0.0417
score: 1.59486
reading: body_without_rotor
seed: 2
generation: 13
candidate: 5
