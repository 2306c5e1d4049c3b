# After the held-out check, past the tuning grid's edge: the chosen setting alone at
# sigma 250 and 300 on the same tuning trials (steers nothing: the choice was made and
# checked on config/bearing_tune.yaml's grid).
settings:
  - {bearing_a_min: 0.05, k: 2.0}
sigmas: [250.0, 300.0]
tuning_trials: [1000, 1001, 1002, 1003, 1004, 1005, 1006, 1007]
duration_s: 250.0
