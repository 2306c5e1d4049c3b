"""Test helper process: republish every message received on /echo_in/<Type> on
/echo_out/<Type>, for each custom hopper message type."""

import rclpy
from rclpy.executors import ExternalShutdownException
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy

import hopper_interfaces_msgs.msg as hm

TYPES = [
    "TipState",
    "GoalDistance",
    "RotorCommand",
    "RotorState",
    "AsmState",
    "TrialStatus",
    "TrialMetrics",
]


def main():
    rclpy.init()
    node = rclpy.create_node("msg_echo")
    qos = QoSProfile(
        depth=100,
        reliability=ReliabilityPolicy.RELIABLE,
        durability=DurabilityPolicy.TRANSIENT_LOCAL,
    )
    keep = []
    for name in TYPES:
        cls = getattr(hm, name)
        pub = node.create_publisher(cls, f"/echo_out/{name}", qos)
        keep.append(node.create_subscription(cls, f"/echo_in/{name}", pub.publish, qos))
    try:
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown()


if __name__ == "__main__":
    main()
