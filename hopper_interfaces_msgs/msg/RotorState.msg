# Measured state of the rotor joint.

std_msgs/Header header              # stamp: sim time; frame_id: "motor"
float64 omega_rad_s                 # rad/s, measured rotor angular velocity about the motor axis
float64 angle_rad                   # rad, rotor angle wrapped to [0, 2*pi)
float64 commanded_omega_rad_s       # rad/s, the command currently applied
