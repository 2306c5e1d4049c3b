asm:
  activity: bearing  # offsets: asm_node.yaml (hopper-bearing gaits)
