# Commanded rotor (eccentric mass) frequency, the ASM state omega of paper Eq. 12.

std_msgs/Header header   # stamp: stamp of the GoalDistance reading this command answers (sim time)
float64 omega_rad_s      # rad/s, rotor angular velocity about the motor axis; 0 <= omega <= sim limit
string controller        # the sending controller's node name: the simulator applies only
                         # its graph's controller (or, with none started, the first that answers)
