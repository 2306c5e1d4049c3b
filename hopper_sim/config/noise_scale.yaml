# The scale of Eq. 12's noise (hopper_sim.science.noise): eps ~ N(0, (noise_gain * sigma)^2).
# The paper gives sigma (Sec. 4.2: 50, 100, 150, 200) but not the unit eps is drawn in
# under its solver; noise_gain is that unit, an unknown identified on Fig. 8 ALONE:
# the ladder statements below were written from the text and fixed here before any
# Fig. 9 run used a gain (docs/paper.md, "The noise scale").
#
# The ladder runs the ASM core alone (Eqs. 12-14, asm_node.yaml's values) at the start's
# distance, d = |(1, 1)| m, held: Fig. 8's trials start there and its omega(t) panels are
# what is compared. Switches: passes between the attractors' basins (TrialMetrics').
ladder:
  distance_m: 1.4142135623730951   # Sec. 4.1: start (0, 0), goal (1, 1)
  # a trial: common/paper.py's TRIAL_DURATION_S (Sec. 4.1) unless given here as duration_s:
  trials: [3000, 3001, 3002, 3003, 3004, 3005, 3006, 3007, 3008, 3009,
           3010, 3011, 3012, 3013, 3014, 3015, 3016, 3017, 3018, 3019]  # trial_seed(sigma, t);
                                   # 20 a sigma as Fig. 9's points; apart from the goal search's
                                   # tuning (1000-1003) and held-out (0-19) trials
  # The statements, one per panel of Fig. 8 (Sec. 4.2's words in docs/paper.md):
  still_sigma: 50.0                # 8a "omega will fluctuate around the first attractor":
                                   #    no trial leaves the first well
  starts_sigma: 100.0              # 8b "starts to be able to perform another type of behavior":
                                   #    some trials reach the second well, not all
  alternates_sigma: 150.0          # 8c "adequately explores the two behavioral primitives":
  alternates_min_switches: 2       #    the median trial goes to the second well and back
  frequent_sigma: 200.0            # 8d "omega can quickly reach very low or high values":
  frequent_min_switches: 20        #    median switches at least this (goal_search.yaml's
                                   #    switches_200, "alternates often") and above 8c's
  # The map over (sigma, gain): the figure, not the band (10 trials a point, the first ten).
  map_sigmas: [0.0, 400.0, 25.0]   # start, stop (inclusive), step
  map_gains: [0.5, 3.0, 0.1]
  map_trials: 10
  # The band: every gain of this grid is tested on all four statements with all trials.
  band_gains: [0.5, 3.0, 0.05]
