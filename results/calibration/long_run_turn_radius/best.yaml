body_mass_kg: 0.331
beam_linear_density_kg_per_m: 0.1879
foot_linear_density_kg_per_m: 0.2092
joint_damping_n_m_s_per_rad: 0.0502
rotor_offset_y_m: -0.0442
l_o_direction_rad: 3.3858
search_values:
  motor_mass_kg: 0.0383851
  beam_linear_density_kg_per_m: 0.187872
  joint_damping_n_m_s_per_rad: 0.0502077
  rotor_offset_y_m: -0.0441806
  l_o_direction_rad: 3.3858
motor_mass_kg (derived): 0.0384
score: 1.79761
reading: body_without_rotor
seed: 3
generation: 5
candidate: 1
