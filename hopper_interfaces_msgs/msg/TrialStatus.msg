# Phase of the running trial, published by the simulator.

uint8 PHASE_RUNNING = 0
uint8 PHASE_UNSTABLE = 1          # a body part other than the foot touched the ground; trial over
uint8 PHASE_FINISHED = 2          # the configured duration elapsed; trial over
uint8 PHASE_FAILED = 3            # the simulator could not go on (bad state, error); trial over
uint8 PHASE_COMMAND_TIMEOUT = 4   # real-time mode: no fresh command within the watchdog timeout, rotor stopped
uint8 PHASE_WAITING = 5           # lockstep mode: waiting for the command of the current step

std_msgs/Header header                 # stamp: sim time
uint8 phase                            # one of PHASE_*
float64 sim_time_s                     # s, sim time
string reason                          # human-readable reason for the phase (empty while running)
uint32 commands_applied                # commands accepted and applied so far
uint32 rejected_non_finite             # commands rejected: NaN or +-inf
uint32 rejected_out_of_range           # commands rejected: omega < 0 or above the limit
uint32 rejected_stale                  # commands rejected: stamp older than the current step
uint32 rejected_foreign                # commands ignored: from another controller than the graph's
