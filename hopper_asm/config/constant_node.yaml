# Parameters of the constant controller (hopper_asm/constant_node.py).
hopper_constant:
  ros__parameters:
    omega_rad_s: 42.5             # fixed rotor frequency (Sec. 3.2 sweeps 0..50 rad/s)
