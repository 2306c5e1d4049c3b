# The search for a tumble nearly in place (docs/guidance.md): config/guidance.yaml with
# search.slow_speed_max_mm_s 3.0 (the guided body's slow gait: 2.6 mm/s), fixed before it ran.
# Guidance: the distance feedback (asm_node.yaml's activity, the paper's A = k/d) against
# its control (activity 'constant': the same ASM and noise, A held at the start's k/d, no
# sensing), with the goal at bearings all around the start (hopper-guidance,
# hopper_sim.science.guidance, docs/guidance.md). Fixed before any run it steers.

bearings: 8                  # goals at 360/8 deg steps around the start, at the paper's goal's
                             # distance; bearing 0 is the paper's goal (sim_node.yaml, Sec. 4.1)
# The sigmas (Sec. 4.2) and the trial's 250 s (Sec. 4.1) are the paper's
# (hopper_sim/common/paper.py), unless given here as sigmas: / duration_s:.
near_m: [0.5]                # "within": the share of trials that come this close at some time,
                             # beside common/paper.py's NEAR_M (0.3 m)

# Noise trials: trial_seed(sigma, T) of these trial numbers (hopper_sim.common.seeds).
# tuning: what measures and steers (the screen, the search, the maps of this page);
# check: held out, fixed here before any run, never used by a search, run once through
# the graph for the setting the search offers. Its numbers are in no other config and were
# run by nothing before they were written here (0-19: the noise sweep's, 1000-1003 and
# 2000: the goal search's; 3000-3019 are also the ladder's, ASM-alone tuning trials).
# first_check: the first held-out set, used once, by the check of the map's guided body
# (docs/guidance.md); kept to report that check again, never to run a new one.
trials:
  tuning: [3000, 3001, 3002, 3003, 3004, 3005, 3006, 3007]
  check: [9100, 9101, 9102, 9103, 9104, 9105, 9106, 9107, 9108, 9109,
          9110, 9111, 9112, 9113, 9114, 9115, 9116, 9117, 9118, 9119]
  first_check: [9000, 9001, 9002, 9003, 9004, 9005, 9006, 9007, 9008, 9009,
                9010, 9011, 9012, 9013, 9014, 9015, 9016, 9017, 9018, 9019]

# Fig. 8a and 8b's words as statements (Sec. 3.2, 4.2), written from the text and fixed
# here before any run they steer (science/guidance/statements.py). The body's screen: the
# first two cost ~20 s of one core a body; the third is read off a measurement's trials.
statements:
  slow_wander:                 # Fig. 8a, sigma 50: the robot "explores at low travelling speed
    sigma: 50.0                #   while changing its directions randomly"
    duration_s: 100.0
    trials: [3100, 3101, 3102, 3103, 3104, 3105]
    smooth_s: 5.0              # the heading smoothed over this before its turns are read
    spread_min_deg: 30.0       # across trials: the net heading change's standard deviation
    turn_min_deg: 10.0         # within a trial: it turns each way by at least this (its largest
                               #   rise above a running minimum, and fall below a running maximum)
    both_ways_min_share: 0.5   # ... in at least this share of the trials
  slow_turns:                  # Sec. 3.2 and Fig. 8a: the slow gait "changes its direction"
    duration_s: 60.0           # the slow attractor held (asm_node.yaml), fitted from 10 s; its
                               # heading turns at least config/calibration.yaml's
                               # slow_min_turn_rad_s (2 deg/s, Fig. 8a's arrows 50 s apart)
  fast_straight:               # Sec. 3.2 and Fig. 8b: the fast gait "keeps its direction"
    duration_s: 60.0           # the fast attractor held (asm_node.yaml), fitted from 10 s
    radius_min_m: 2.83         # turn radius: twice the start distance ("well above" it)
  starts_8b:                   # Fig. 8b, sigma 100: some trials reach the second well, clearly
    sigma: 100.0               #   away from the band's edge (the feedback's trials at 100)
    share: [0.2, 0.8]

# The body's box for the screen and the map (hopper-guidance screen / map): the goal
# search's unknowns (config/goal_search.yaml), each range widened where the paper leaves
# the value open, so that an edge of the goal search's box is not taken for a limit.
# facing is not searched: with goals at every 45 deg, a body turned by pi faces the same
# goals. Points: a scrambled Sobol sequence (seed 0) over the box, in order.
box:
  motor_mass_kg: [0.015, 0.080]
  beam_linear_density_kg_per_m: [0.08, 0.30]
  joint_damping_n_m_s_per_rad: [0.005, 0.12]
  rotor_offset_y_m: [-0.10, 0.0]
  l_o_direction_rad: [2.8, 4.0]
  rotor_shaft_tilt_rad: [-1.5708, 1.5708]

# The guided body's search (hopper-guidance search, science/guidance/search.py), on the
# tuning trials only. Stage 1, seconds a body: CMA-ES over the box above on Sec. 3.2's
# statements under the goal search's gate (config/goal_search.yaml statements), the slow
# gait's turning (statements.slow_turns: the tumble) and the fast gait's straightness
# (statements.fast_straight: the run); a body passes when all three hold. Stage 2, minutes
# a body: both arms on the passing bodies of lowest cost, all goals.
search:
  seed: 0                      # the optimiser's
  start:                       # the guided body of the map (docs/guidance.md), which breaks
    motor_mass_kg: 0.0374      #   Sec. 3.2: the search starts where guidance was seen
    beam_linear_density_kg_per_m: 0.1460
    joint_damping_n_m_s_per_rad: 0.0722
    rotor_offset_y_m: -0.0170
    l_o_direction_rad: 3.2359
    rotor_shaft_tilt_rad: -1.3308
  optimizer:
    population: 8
    sigma0: 0.25               # unit-cube lengths
  straight_weight: 3.0         # cost of the turning's and straightness's shortfalls (fractions)
  bonus: 0.5                   # less up to this for the fast run's speed, full at:
  speed_full_mm_s: 11.3        # the start distance in half a trial (1.414 m / 125 s)
  statements_weight: 0.25      # plus this x the statements penalty / the gate (nearer Sec. 3.2)
  apart: 0.1                   # stage 2's bodies at least this far apart (unit-cube length)
  slow_speed_max_mm_s: 3.0     # null: any slow speed Sec. 3.2 allows (1-10 mm/s); a value: the
                               # slow gait also no faster than this (a tumble nearly in place)
