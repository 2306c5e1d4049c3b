"""The graph's topic contract: names and QoS, in one place (see README "Topic contract").

Imports only rclpy.qos value types; used by every node, the recorder and the tests.
"""

from rclpy.qos import (
    DurabilityPolicy,
    HistoryPolicy,
    QoSProfile,
    ReliabilityPolicy,
)

CLOCK = "/clock"
POSE = "/hopper/pose"  # geometry_msgs/PoseStamped: J (beam-foot point), foot heading
TIP_STATE = "/hopper/tip_state"  # hopper_interfaces_msgs/TipState, tip_rate_hz
ROTOR_STATE = "/hopper/rotor_state"  # hopper_interfaces_msgs/RotorState, once per control period
GOAL_DISTANCE = (
    "/hopper/goal_distance"  # hopper_interfaces_msgs/GoalDistance, once per control period
)
TRIAL_STATUS = "/hopper/trial_status"  # hopper_interfaces_msgs/TrialStatus, once per control period
ROTOR_COMMAND = "/hopper/rotor_command"  # hopper_interfaces_msgs/RotorCommand, controller -> sim
ASM_STATE = "/hopper/asm_state"  # hopper_interfaces_msgs/AsmState, once per control step
TRIAL_METRICS = "/hopper/trial_metrics"  # hopper_interfaces_msgs/TrialMetrics, recorder
MARKERS = "/hopper/markers"  # visualization_msgs/MarkerArray, ~25 Hz sim time
ROBOT_DESCRIPTION = "/robot_description"  # std_msgs/String (URDF), transient local

# Data streams: reliable, keep a deep history so a slow recorder drops nothing.
STREAM = QoSProfile(
    depth=1000, history=HistoryPolicy.KEEP_LAST, reliability=ReliabilityPolicy.RELIABLE
)
# The control loop (readings and commands): reliable and transient local, so a message
# sent before the peer matched still arrives (lockstep must never lose a step).
CONTROL = QoSProfile(
    depth=100,
    history=HistoryPolicy.KEEP_LAST,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.TRANSIENT_LOCAL,
)
# Latched: the last value for late joiners (robot description).
LATCHED = QoSProfile(
    depth=1, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL
)
