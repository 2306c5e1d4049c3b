"""The replay's node side (``hopper-replay``): ``Player`` publishes a bag's messages on a
node with their recorded QoS, at their recorded log times over ``--rate`` (the pacing,
/clock published on the way), after its waits for subscribers and for a resume.

Payloads are published as recorded (serialized CDR, no re-serialization). Every wait is
cut into steps of ``STOP_POLL_S`` that look for a stop signal: SIGINT or SIGTERM stops
it wherever it is (before, ``--rate 1e-6`` waited between two messages through SIGTERM:
alive 16 s after ``timeout 8``).
"""

from __future__ import annotations

import math
import time

import rclpy
from rclpy.duration import Duration
from rosgraph_msgs.msg import Clock

from hopper_sim.common import contract
from hopper_sim.common.ros_time import to_stamp
from hopper_sim.recording.bag_reader import BagTopic
from hopper_sim.recording.playback import PlayOptions, ReadAhead
from hopper_sim.recording.ros_types import message_class, qos_from_dicts
from hopper_sim.ros import qos
from hopper_sim.ros.node_main import stop_requested

PROG = "hopper-replay"
# The longest a wait goes without looking for a stop signal (s): each wait is cut into
# steps no longer than this (a sleep resumes after the handler has run, PEP 475).
STOP_POLL_S = 0.05
ACK_TIMEOUT_S = 5.0  # how long the end waits for the subscribers' acks (s)
RESUME_SERVICE = f"/{contract.REPLAY_NODE}/resume"


class Player:
    """Publishes a bag's messages on ``node`` with their recorded QoS and timing; its
    publishers are made up front for the ``topics`` the bag's summary lists (and for
    any other as its first message comes: a bag cut short has no summary)."""

    def __init__(self, node, topics: dict[str, BagTopic], opts: PlayOptions):
        self.node, self.opts = node, opts
        self.sent = 0  # messages published so far, every pass
        self.pubs = {}
        for t in topics.values():
            if opts.plays(t.name):
                self._publisher(t)
        self.clock_pub = (
            node.create_publisher(Clock, contract.CLOCK, qos.STREAM)
            if opts.clock_hz is not None
            else None
        )
        self.paused = opts.start_paused
        from std_srvs.srv import Trigger

        self._resume_srv = node.create_service(Trigger, RESUME_SERVICE, self._resume)

    def _publisher(self, t: BagTopic):
        pub = self.pubs.get(t.name)
        if pub is None:
            pub = self.pubs[t.name] = self.node.create_publisher(
                message_class(t.type), t.name, qos_from_dicts(t.offered_qos)
            )
        return pub

    def _resume(self, _request, response):
        self.paused = False
        response.success, response.message = True, "resumed"
        return response

    @property
    def waits(self) -> list[str]:
        return list(self.pubs) if self.opts.wait_for == ("*",) else list(self.opts.wait_for)

    def wait_for_subscribers(self) -> bool:
        """Until each ``wait_for`` topic has a subscriber (True at once without any), or
        the timeout (False)."""
        waits = self.waits
        if not waits:
            return True
        limit = self.opts.wait_timeout_s
        print(
            f"{PROG}: waiting for a subscriber on {', '.join(waits)} "
            f"({'for ever' if math.isinf(limit) else f'at most {limit:g} s'})",
            flush=True,
        )
        deadline = time.monotonic() + limit
        while time.monotonic() < deadline and not stop_requested():
            if all(self.pubs[t].get_subscription_count() > 0 for t in waits):
                return True
            rclpy.spin_once(self.node, timeout_sec=STOP_POLL_S)
        return False

    def play(self, first, stream: ReadAhead, reopen=None) -> int:
        """Play ``first`` and the rest of ``stream``; with ``loop``, again from
        ``reopen()`` (a fresh stream and its first message) until stopped. The number
        of messages sent, every pass."""
        while first is not None:  # None: a stop came while the next pass opened
            self.play_once(first, stream)
            if not self.opts.loop or stop_requested() or reopen is None:
                break
            first, stream = reopen()
        deadline = time.monotonic() + ACK_TIMEOUT_S
        for pub in self.pubs.values():
            while not stop_requested() and time.monotonic() < deadline:
                if pub.wait_for_all_acked(Duration(seconds=STOP_POLL_S)):
                    break
        return self.sent

    def _sleep(self, seconds: float) -> None:
        end = time.monotonic() + seconds
        while not stop_requested() and (left := end - time.monotonic()) > 0:
            time.sleep(min(left, STOP_POLL_S))

    def _wait_resumed(self) -> None:
        print(
            f"{PROG}: paused; resume with: ros2 service call {RESUME_SERVICE} std_srvs/srv/Trigger",
            flush=True,
        )
        while self.paused and not stop_requested():
            rclpy.spin_once(self.node, timeout_sec=STOP_POLL_S)

    def _next(self, stream: ReadAhead):
        """The stream's next message (None at its end or on a stop)."""
        while not stop_requested():
            try:
                return stream.next(STOP_POLL_S)
            except TimeoutError:
                continue
        return None

    def play_once(self, m, stream: ReadAhead) -> None:
        """One pass: ``m``, then the stream, from the start offset for the playback
        duration (both in log time), each message at its log time over ``rate``."""
        opts = self.opts
        self._sleep(opts.delay_s)
        if self.paused:
            self._wait_resumed()
        t0 = m.log_time_ns + round(opts.start_offset_s * 1e9)
        span = opts.playback_duration_s
        t_end = math.inf if math.isinf(span) else t0 + round(span * 1e9)
        self._wall0 = time.monotonic()
        self._next_clock = self._wall0
        while m is not None and not stop_requested():
            if m.log_time_ns > t_end:
                return
            if m.log_time_ns >= t0:
                if not self._wait_until(m.log_time_ns, t0):
                    return
                if self.clock_pub:
                    self.clock_pub.publish(Clock(clock=to_stamp(m.log_time_ns)))
                self._publisher(m.topic).publish(m.data)
                self.sent += 1
            m = self._next(stream)

    def _wait_until(self, log_ns: int, t0: int) -> bool:
        """Until the wall time of log time ``log_ns`` (/clock published on the way);
        False on a stop."""
        rate, clock_pub = self.opts.rate, self.clock_pub
        due = self._wall0 + (log_ns - t0) * 1e-9 / rate
        period = 1.0 / self.opts.clock_hz if clock_pub else None
        step = STOP_POLL_S if clock_pub is None else min(period / 4, STOP_POLL_S)
        while True:
            if stop_requested():
                return False
            now = time.monotonic()
            if clock_pub and now >= self._next_clock:
                bag_ns = t0 + round((now - self._wall0) * rate * 1e9)
                clock_pub.publish(Clock(clock=to_stamp(min(bag_ns, log_ns))))
                self._next_clock += period
            if now >= due:
                return True
            time.sleep(min(due - now, step))
