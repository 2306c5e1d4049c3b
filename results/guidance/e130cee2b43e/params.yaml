sim:
  model_file: results/guidance/e130cee2b43e/robot.yaml
