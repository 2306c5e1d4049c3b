sim:
  model_file: /work/main/results/goal_search/8762ac854928/robot.yaml
  goal_x_m: 1.0
  goal_y_m: 1.0
asm:
  noise_gain: 1.3
