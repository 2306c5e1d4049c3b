# The robot's only sensor (paper Eq. 14): distance d(t) from the point connecting
# the beam and the foot to the goal. Published once per control period.

std_msgs/Header header        # stamp: sim time t_k of control step k; frame_id: "world"
float64 distance_m            # m, Euclidean distance in the x-y plane
geometry_msgs/Point goal      # m, world frame; z is 0
