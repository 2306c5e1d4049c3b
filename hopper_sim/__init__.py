"""hopper_sim: the curved beam hopping robot (Nurzaman et al., Entropy 2014, Section 3).

Pure-Python cores (no rclpy): robot description, contact model, physics, metrics,
bag writing and offline analysis. Thin rclpy adapters: ``*_node.py``.
"""
