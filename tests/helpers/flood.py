"""A stranger on the domain: publishes std_msgs/String on a topic as fast as it can,
bounded in count and time (``flood.py TOPIC MAX_MESSAGES MAX_SECONDS``); prints the
number sent."""

import sys
import time

import rclpy
from std_msgs.msg import String


def main() -> int:
    topic, max_n, max_s = sys.argv[1], int(sys.argv[2]), float(sys.argv[3])
    rclpy.init()
    node = rclpy.create_node("stranger_flood")
    pub = node.create_publisher(String, topic, 10)
    msg = String(data="x" * 64)
    sent, deadline = 0, time.monotonic() + max_s
    try:
        while sent < max_n and time.monotonic() < deadline:
            pub.publish(msg)
            sent += 1
    except KeyboardInterrupt:
        pass
    print(sent, flush=True)
    node.destroy_node()
    rclpy.try_shutdown()
    return 0


if __name__ == "__main__":
    sys.exit(main())
