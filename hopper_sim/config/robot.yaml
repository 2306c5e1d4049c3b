# Curved beam hopping robot: one source of truth for the body (read by hopper_sim.robot_params).
# Values from the paper (Nurzaman et al., Entropy 2014) cite their table; every value the
# paper does not give is marked ASSUMED with the reason. Lengths m, angles rad, masses kg,
# spring constants N m/rad ("N/rad" in Table 1: torsional springs), damping N m s/rad.

# --- Table 1: mechanical parameters -------------------------------------------------
l_o_m: 0.160            # Table 1: supplementary segment, beam tip -> motor
l_r_m: 0.030            # Table 1: supplementary segment, motor -> rotating object (eccentricity)
l_b1_m: 0.305           # Table 1: forefoot and hindfoot bar length (G1-G2, G3-G4), along y
l_b2_m: 0.275           # Table 1: bar joining forefoot and hindfoot, along x
l_b3_m: 0.082           # Table 1: forefoot -> beam-foot connection point J, along x
l_y_m: [0.151, 0.141, 0.135, 0.145]   # Table 1: l_y1..l_y4, total length of the two
                                      # segments joined by yaw joint i (each half of it)
# Table 1: alpha_p1 is printed in rad, alpha_p2..4 in "deg"; 2.570, 1.665, 1.803 deg would
# make the beam nearly fold back on itself, while as rad they close the C-shaped beam of
# Fig. 2. Read as rad (docs/paper.md).
alpha_p_rad: [2.554, 2.570, 1.665, 1.803]
k_p_n_m_per_rad: [15.0, 13.0, 13.0, 13.0]   # Table 1: k_p1 = 15, k_p2..k_p4 = 13
k_y_n_m_per_rad: [3.517, 3.517, 3.517, 3.517]  # Table 1: k_y1..k_y4 = 3.517
rotor_mass_kg: 0.030    # Table 1: m, the rotating (eccentric) object
# Table 1: M, not defined in the text. Read as the mass of the whole body without the
# rotating object (foot + beam + motor); the motor gets what the foot and beam leave
# (0.04375 kg, identified). Read as the motor alone (0.331 kg) the body stands after the
# quasi-static settle but barely moves at any omega (<= 0.24 mm/s) and touches the
# ground at 10 rad/s; read as including m, 27.5 rad/s walks fast and straight
# (results/calibration/readings.csv, docs/calibration.md).
body_mass_kg: 0.331

# --- Table 2: ground contact model (Eqs. 2-7), per contact point G1..G4 ---------------
ground:
  k_x_n_per_m: 10.0
  k_y_n_per_m: 10.0
  k_z_n_per_m: 100000.0
  d_x_n_s_per_m: 10.0
  d_y_n_s_per_m: 10.0
  d_z_n_s_per_m: 10.0

# --- ASSUMED: not in the paper ------------------------------------------------------
# The values marked IDENTIFIED are the goal identification's body `dfba459ead41`
# (hopper-goal-search: Sec. 3.2's statements as constraints, penalty 0.011; Fig. 9's shape
# on the tuning seeds at asm_node.yaml's noise_gain 1.3, Fig. 8's band; checked on the
# held-out seeds through the graph; docs/identification.md, results/goal_search/). The
# ranges are the search's (config/goal_search.yaml). The motor's mass was searched
# (0.020-0.060 kg); the foot takes what the beam and the motor leave of M:
# motor = M - beam - foot = 0.04375 kg. The body fitted to Sec. 3.2 alone (hopper-calibrate,
# docs/calibration.md) is results/calibration/best.yaml.
# Beam mass per length. IDENTIFIED in 0.12-0.26 kg/m (at the top of its range). The range comes from an aluminium
# strip whose bending stiffness gives Table 1's k_p: EI = k_p * l_y ~ 1.9 N m^2 with
# E = 70 GPa and a 30 mm wide strip needs h ~ 2.2 mm, i.e. ~0.18 kg/m (1.5-3 mm strips).
beam_linear_density_kg_per_m: 0.26
beam_width_m: 0.030          # ASSUMED: strip width (visual and collision shape only)
beam_thickness_m: 0.004      # ASSUMED: collision/visual thickness of a segment box
# Foot: the paper calls it a "large foot base"; aluminium bars of this mass per length
# (3 bars, 0.885 m in all -> 0.168 kg). Not searched: (M - beam - motor) / 0.885 m. A
# heavier foot also keeps the stiff ground (k_z = 1e5 N/m) stable at dt 1/2000 s.
foot_linear_density_kg_per_m: 0.1565339196514231
foot_bar_height_m: 0.010     # ASSUMED: bar section (visual/collision), contact points at its bottom
# Joint damping. IDENTIFIED in 0.015-0.06 N m s/rad: the paper's Simmechanics joints have
# unknown damping; a real aluminium beam is lightly damped.
joint_damping_n_m_s_per_rad: 0.046110617179249566
# "only one rotating object on the right side" (Sec. 3.2): lateral offset of the
# rotating object from the beam's plane, to the right (-y) of the robot. IDENTIFIED in
# -0.08 to -0.02 m (a rotor on the motor shaft, beside a 40 mm motor).
rotor_offset_y_m: -0.04129907405842969
# Direction of the rotor's shaft: the motor's y axis (across the beam's plane, the
# rotating object "on the right side", Sec. 3.2) turned about l_o by this angle. 0 spins
# the mass in the beam's plane (x-z); Fig. 2 does not show the shaft. IDENTIFIED in
# 0-pi/2 (35 deg).
rotor_shaft_tilt_rad: 0.6060771228129207
# Direction of the supplementary segment l_o in the x-z plane at rest, measured from +x
# towards +z: pi is horizontal and backwards, larger turns it down. IDENTIFIED in
# pi-3.74 rad: Fig. 2b is not legible in the text we have. Continuing the last beam
# segment (3.97 rad) the body stands, but a body part strikes the ground at 15-27.5
# rad/s in 5 of 23 runs and 27.5 walks fast and straight (results/calibration/readings.csv).
# 3.74 rad (the top of the range) is 34 deg below horizontal.
l_o_direction_rad: 3.74
motor_radius_m: 0.015        # ASSUMED: motor body, a cylinder along y (visual/collision)
motor_length_m: 0.040        # ASSUMED
rotor_max_torque_n_m: 2.0    # ASSUMED: the rotor speed is imposed (the paper's omega); stall torque
