# State of the beam tip (the motor housing at the free end of the curved beam).
# The paper's Fig. 4 takes the FFT of this signal along x, y and z.

std_msgs/Header header               # stamp: sim time of the sample; frame_id: "world"
geometry_msgs/Point position         # m, world frame
geometry_msgs/Vector3 velocity       # m/s, world frame
geometry_msgs/Vector3 acceleration   # m/s^2, world frame (difference of velocity over the publish period)
