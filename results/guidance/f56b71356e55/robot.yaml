# Body f56b71356e55 of results/guidance/search, facing 0 (hopper-goal-search export, as
# candidate 09a5fca15b08 of that directory): searched values
#   motor_mass_kg: 0.0298704
#   beam_linear_density_kg_per_m: 0.202086
#   joint_damping_n_m_s_per_rad: 0.0860194
#   rotor_offset_y_m: -0.0542513
#   l_o_direction_rad: 3.47261
#   rotor_shaft_tilt_rad: 0.677963
#   facing: 0
l_o_m: 0.16
l_r_m: 0.03
l_b1_m: 0.305
l_b2_m: 0.275
l_b3_m: 0.082
l_y_m:
- 0.151
- 0.141
- 0.135
- 0.145
alpha_p_rad:
- 2.554
- 2.57
- 1.665
- 1.803
k_p_n_m_per_rad:
- 15.0
- 13.0
- 13.0
- 13.0
k_y_n_m_per_rad:
- 3.517
- 3.517
- 3.517
- 3.517
rotor_mass_kg: 0.03
body_mass_kg: 0.331
beam_linear_density_kg_per_m: 0.202086
beam_width_m: 0.03
beam_thickness_m: 0.004
foot_linear_density_kg_per_m: 0.2096456587570622
foot_bar_height_m: 0.01
joint_damping_n_m_s_per_rad: 0.0860194
rotor_offset_y_m: -0.0542513
rotor_shaft_tilt_rad: 0.677963
l_o_direction_rad: 3.47261
motor_radius_m: 0.015
motor_length_m: 0.04
rotor_max_torque_n_m: 2.0
ground:
  k_x_n_per_m: 10.0
  k_y_n_per_m: 10.0
  k_z_n_per_m: 100000.0
  d_x_n_s_per_m: 10.0
  d_y_n_s_per_m: 10.0
  d_z_n_s_per_m: 10.0
