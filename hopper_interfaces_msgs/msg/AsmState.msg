# Internals of one attractor selection mechanism step (paper Eqs. 12-14), for offline analysis.

std_msgs/Header header             # stamp: stamp of the GoalDistance reading this step answers (sim time)
float64 distance_m                 # m, the input d(t)
float64 activity                   # A(t) (1/m for A = k/d with k in m)
float64 omega_rad_s                # rad/s, omega after the step (the command sent)
float64 noise_rad_s2               # rad/s^2, the noise sample eps(t) used in this step
float64 drift_rad_s2               # rad/s^2, -dU/domega * A at the start of the step
float64 sigma                      # rad/s^2, standard deviation of eps
int32 nearest_attractor            # index into attractors_rad_s of the basin omega is in
float64[] attractors_rad_s         # rad/s, the attractors of U
