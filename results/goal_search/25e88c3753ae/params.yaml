sim:
  model_file: /work/main/results/goal_search/25e88c3753ae/robot.yaml
  goal_x_m: 1.0
  goal_y_m: 1.0
