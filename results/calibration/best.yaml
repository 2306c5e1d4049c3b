body_mass_kg: 0.331
beam_linear_density_kg_per_m: 0.2136
foot_linear_density_kg_per_m: 0.1897
joint_damping_n_m_s_per_rad: 0.043
rotor_offset_y_m: -0.0303
l_o_direction_rad: 3.5573
motor_mass_kg (derived): 0.0409
score: 1.47568
reading: body_without_rotor
seed: 1
generation: 6
candidate: 3
