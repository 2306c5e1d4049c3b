# Parameters of the Foxglove bridge (hopper_sim/nodes/foxglove_bridge.py); one source of truth.
hopper_foxglove:
  ros__parameters:
    host: "127.0.0.1"          # where the WebSocket server listens: this machine only. Another
                               # address opens the graph to whoever reaches it (a warning says so)
    port: 8765                 # Foxglove's default (ws://localhost:8765); 0 = any free port
    port_file: ""              # the bound port is written here once serving ("" = nowhere)
    relay_all: false           # every topic on the domain, not only the graph's contract topics
    discovery_period_s: 0.5    # wall seconds between looks for new topics
