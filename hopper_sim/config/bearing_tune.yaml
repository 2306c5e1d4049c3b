# The bearing activity's two values left open when it was written (bearing_a_min 0.05,
# k = 1 m), tuned on seeds of their own before a check on the held-out ones
# (hopper-bearing tune, hopper_sim.science.bearing.tune; docs/experiments.md).
# Fixed before any of these trials ran.

# Each setting: asm_node.yaml values over its defaults (activity bearing, its two gait
# offsets, noise gain 1.3). k scales A as a whole, bearing_a_min is A's floor facing away.
settings:
  - {bearing_a_min: 0.0}
  - {bearing_a_min: 0.05}            # as first set
  - {bearing_a_min: 0.25}
  - {bearing_a_min: 0.5}
  - {bearing_a_min: 0.05, k: 0.5}
  - {bearing_a_min: 0.05, k: 2.0}
sigmas: [100.0, 150.0, 200.0]        # the paper's grid where the robot moves (50: barely)
# trial_seed(sigma, t) of these t: never 0-19, the held-out campaign's (goal_search.yaml)
tuning_trials: [1000, 1001, 1002, 1003, 1004, 1005, 1006, 1007]
# A trial lasts common/paper.py's TRIAL_DURATION_S (Sec. 4.1) unless given here as duration_s:.
# The choice, by this rule alone: the (setting, sigma) of the lowest average distance
# over its tuning trials; a tie (within 1 mm) goes to the lower minimum distance. The
# check: that setting's noise sweep on the held-out seeds (the paper's four sigmas, 20
# trials each) against k/d's at the same seeds.
