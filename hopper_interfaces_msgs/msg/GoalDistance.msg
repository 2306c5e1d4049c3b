# The robot's sensors (paper Eq. 14; Sec. 5 for the bearing): distance d(t) from the
# point connecting the beam and the foot to the goal, and the goal's bearing from the
# foot's heading. Published once per control period; bags recorded before the bearing
# was added carry no bearing_rad (their schema says so).

std_msgs/Header header        # stamp: sim time t_k of control step k; frame_id: "world"
float64 distance_m            # m, Euclidean distance in the x-y plane
geometry_msgs/Point goal      # m, world frame; z is 0
float64 bearing_rad           # rad, (-pi, pi], counter-clockwise: from the foot's heading (its +x, the yaw of /hopper/pose) to the direction from that point to the goal
