sim:
  model_file: results/guidance/f56b71356e55/robot.yaml
  goal_x_m: 1.0
  goal_y_m: 1.0
