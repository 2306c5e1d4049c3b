asm:
  activity: progress
