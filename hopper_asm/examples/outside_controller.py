#!/usr/bin/env python3
"""A controller written against the topic contract only (docs/contract.md), as
someone would for their own hardware-style experiment: it imports nothing of hopper but
the message package.

Rule (a run-and-tumble, no ASM): keep the current rotor frequency while the goal distance
shrinks, switch to the other one when it grows.

    ROS_DOMAIN_ID=<id printed by hopper-demo --controller none> \
        ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST \
        .venv/bin/python hopper_asm/examples/outside_controller.py

From another machine (``hopper-demo --controller none --discovery subnet``): the same,
with ``ROS_AUTOMATIC_DISCOVERY_RANGE=SUBNET`` (hopper-demo prints the line to run;
docs/contract.md lists the UDP ports to open). ROS arguments pass through
(``--ros-args -r __node:=...``).
"""

import signal
import sys

import rclpy
from rclpy.executors import ExternalShutdownException
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy

from hopper_interfaces_msgs.msg import GoalDistance, RotorCommand

# The contract's control QoS: reliable, transient local, depth 100.
CONTROL_QOS = QoSProfile(
    depth=100, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL
)
FREQUENCIES_RAD_S = (27.5, 42.5)  # the paper's two behavioural primitives (Sec. 3.2)


def main() -> int:
    # Ctrl-C / SIGTERM: rclpy's own handler shuts the context down and the loop below ends.
    # Python's handler is silenced, so no KeyboardInterrupt is raised at a random point
    # inside rclpy; the bounded waits end the loop even if the wake-up is lost (seen once:
    # a plain rclpy.spin waited for ever after a SIGINT).
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, lambda *_: None)
    rclpy.init(args=sys.argv)
    node = rclpy.create_node("outside_controller")
    pub = node.create_publisher(RotorCommand, "/hopper/rotor_command", CONTROL_QOS)
    state = {"choice": 0, "last_d": None, "answered": {}}

    def on_reading(msg: GoalDistance) -> None:
        key = (msg.header.stamp.sec, msg.header.stamp.nanosec)
        if key not in state["answered"]:  # a re-sent reading gets the same answer
            if state["last_d"] is not None and msg.distance_m > state["last_d"]:
                state["choice"] = 1 - state["choice"]
            state["last_d"] = msg.distance_m
            state["answered"] = {key: FREQUENCIES_RAD_S[state["choice"]]}
        cmd = RotorCommand(omega_rad_s=state["answered"][key], controller=node.get_name())
        cmd.header.stamp = msg.header.stamp  # the contract: answer with the reading's stamp
        cmd.header.frame_id = "motor"
        pub.publish(cmd)

    node.create_subscription(GoalDistance, "/hopper/goal_distance", on_reading, CONTROL_QOS)
    try:
        while rclpy.ok():
            rclpy.spin_once(node, timeout_sec=0.5)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
    return 0


if __name__ == "__main__":
    sys.exit(main())
