"""hopper_asm: the attractor selection mechanism (paper Eqs. 12-14) and the other controllers.

The cores import no rclpy; ``*_node.py`` are the ROS 2 adapters.
"""
