# Running metrics of a trial, computed live by the analysis/recorder node
# (the same definitions as the offline analysis, see README).

std_msgs/Header header            # stamp: sim time of the latest GoalDistance reading
float64 distance_m                # m, current goal distance
float64 mean_distance_m           # m, mean of all goal distance readings so far
float64 min_distance_m            # m, minimum goal distance so far
uint32 readings                   # number of goal distance readings so far
uint32 switches                   # attractor basin changes of omega so far
bool unstable                     # the trial ended unstable
