asm:
  activity: bearing
  bearing_a_min: 0.05
  k: 2.0
