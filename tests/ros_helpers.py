"""rclpy in the test process: one context per test, on the test graph's domain."""

from __future__ import annotations

import threading
import time

from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy

from hopper_sim.ros.participant import Participant

# Reliable + transient local: a late subscriber still gets the last 100 messages.
LATCHED = QoSProfile(
    depth=100, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL
)


class TestParticipant(Participant):
    """The test's own node, spun on a background thread, with collecting helpers."""

    __test__ = False  # not a pytest test class

    def __init__(self, domain_id: int, name: str = "test_participant"):
        self._lock = threading.Lock()
        super().__init__(domain_id, name)

    def collect(self, msg_type, topic: str, qos: QoSProfile | int = 100, raw: bool = False):
        """Subscribe and append every message to the returned list."""
        received: list = []

        def cb(msg):
            with self._lock:
                received.append(msg)

        self.node.create_subscription(msg_type, topic, cb, qos, raw=raw)
        return received

    def publisher(self, msg_type, topic: str, qos: QoSProfile | int | None = None):
        qos = qos or QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE)
        return self.node.create_publisher(msg_type, topic, qos)

    def wait_matched(self, pub, count: int = 1, timeout_s: float = 20.0) -> None:
        deadline = time.monotonic() + timeout_s
        while pub.get_subscription_count() < count:
            if time.monotonic() > deadline:
                raise TimeoutError(f"no subscriber matched {pub.topic_name} within {timeout_s} s")
            time.sleep(0.02)

    def wait_publishers_matched(self, topic: str, count: int = 1, timeout_s: float = 20.0):
        """Until each of this node's subscriptions to ``topic`` has matched ``count``
        publishers: the middleware's match, which a volatile topic needs before its first
        message. The graph's view (``count_publishers``) can list a publisher earlier."""
        subs = [s for s in self.node.subscriptions if s.topic_name == topic]
        assert subs, f"no subscription to {topic}"
        deadline = time.monotonic() + timeout_s
        while min(s.get_publisher_count() for s in subs) < count:
            if time.monotonic() > deadline:
                raise TimeoutError(
                    f"{topic}: not matched with {count} publisher(s) in {timeout_s} s"
                )
            time.sleep(0.02)


def participant_waits(*topics: str, node: str = "test_participant") -> dict:
    """Sim parameters that hold the trial until ``node`` subscribes to each of ``topics``."""
    return {"wait_for_nodes": [node] * len(topics), "wait_for_topics": list(topics)}


def send_command(pub, omega_rad_s: float, stamp_ns: int, controller: str = "test_participant"):
    """Publish a RotorCommand of ``omega_rad_s`` stamped ``stamp_ns`` (ns) on ``pub``."""
    from hopper_interfaces_msgs.msg import RotorCommand

    cmd = RotorCommand(omega_rad_s=omega_rad_s, controller=controller)
    cmd.header.stamp.sec, cmd.header.stamp.nanosec = divmod(stamp_ns, 10**9)
    pub.publish(cmd)
