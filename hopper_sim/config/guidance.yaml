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
# the graph for the adopted setting. The check's numbers are in no other config and were
# run by nothing before this page was written (0-19: the noise sweep's, 1000-1003 and 2000:
# the goal search's; 3000-3019 are also the ladder's, ASM-alone tuning trials).
trials:
  tuning: [3000, 3001, 3002, 3003, 3004, 3005, 3006, 3007]
  check: [9000, 9001, 9002, 9003, 9004, 9005, 9006, 9007, 9008, 9009,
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
