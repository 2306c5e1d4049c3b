"""Replay a recorded bag onto a live graph, as ``ros2 bag play`` does:
``hopper-replay BAG [--rate R] [--loop] [--topics T ...] [--start-offset S] [--clock [HZ]]
[--wait-for T ...|*]``. ``PlayOptions`` holds the options, ``Player`` does the work (the
command line only parses).

Payloads are published as recorded (serialized CDR, no re-serialization), each topic with
the QoS its publishers offered when it was recorded, at the recorded timing scaled by
``--rate``. The timing is the bag's log time, as ``ros2 bag play``'s: ``--start-offset S``
starts S seconds of log time after the first played message, whatever the messages'
header stamps (a recorder of a multi-process graph logs a message at its own clock when it
takes it: -0.3 to +0.65 s from the stamp, measured in 3 s trials). ``--clock`` publishes
/clock from the bag's time (instead of the recorded /clock messages) so use_sim_time nodes
follow the replay. Before sending, the replay waits until a subscriber is matched on the
``--wait-for`` topics (default: any replayed topic).

SIGINT and SIGTERM stop it within ``STOP_POLL_S`` wherever it is (reading the bag, waiting
for a subscriber, between two messages however far apart, waiting for the last acks),
exit 0 as every node of the project after a clean stop; it says how far it got. Before,
``--rate 1e-6`` waited between two messages through SIGTERM (alive 16 s after
``timeout 8``).
"""

from __future__ import annotations

import math
import signal
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

import rclpy
from rclpy._rclpy_pybind11 import RCLError
from rclpy.duration import Duration
from rclpy.exceptions import NotInitializedException
from rclpy.executors import ExternalShutdownException
from rosgraph_msgs.msg import Clock

from hopper_sim.common import contract
from hopper_sim.common.cli import OneLineParser, float_in, positive_float
from hopper_sim.common.contract import STOP_SIGNALS, ExitCode
from hopper_sim.common.ros_time import to_stamp
from hopper_sim.recording.bag_reader import BagError, ReadReport, read_bag
from hopper_sim.recording.ros_types import message_class, qos_from_dicts
from hopper_sim.ros import qos
from hopper_sim.ros.node_main import init, install_stop_handlers, stop_requested

PROG = "hopper-replay"
MAX_OFFSET_S = 9.2e9  # a bag's times are int64 ns: an offset beyond them is no offset
# The longest a wait goes without looking for a stop signal (s): each wait is cut into
# steps no longer than this (a sleep resumes after the handler has run, PEP 475).
STOP_POLL_S = 0.05
ACK_TIMEOUT_S = 5.0  # how long the end waits for the subscribers' acks (s)


@dataclass(frozen=True)
class PlayOptions:
    """How to play a bag.

    rate: playback speed factor (> 0); loop: play again from the start when done;
    topics: topics to play (empty: all); start_offset_s: skip the messages logged less
    than this after the first played one (s of log time);
    clock_hz: publish /clock from the bag's time at this rate (Hz; None: the recorded
    /clock is played as it is); wait_for: topics that need a subscriber before sending
    ("*": every replayed topic; empty: any one); wait_timeout_s: how long to wait (s).
    """

    rate: float = 1.0
    loop: bool = False
    topics: tuple[str, ...] = ()
    start_offset_s: float = 0.0
    clock_hz: float | None = None
    wait_for: tuple[str, ...] = field(default_factory=tuple)
    wait_timeout_s: float = 30.0

    def check(self) -> None:
        clock = 1.0 if self.clock_hz is None else self.clock_hz
        if not all(0 < v < math.inf for v in (self.rate, clock, self.wait_timeout_s)) or not (
            0 <= self.start_offset_s <= MAX_OFFSET_S
        ):
            raise ValueError(
                "--rate, --clock and --wait-timeout must be > 0 and --start-offset >= 0"
            )


def load(bag: Path, opts: PlayOptions):
    """The messages to play, in log-time order, and the reader's report."""
    report = ReadReport()
    wanted, skip_clock = set(opts.topics), opts.clock_hz is not None
    msgs = []
    for m in read_bag(bag, report):
        if stop_requested():  # a large bag takes seconds to read
            break
        if (not wanted or m.topic.name in wanted) and not (
            skip_clock and m.topic.name == contract.CLOCK
        ):
            msgs.append(m)
    return msgs, report


class Player:
    """Publishes a bag's messages on ``node`` with their recorded QoS and timing."""

    def __init__(self, node, msgs, opts: PlayOptions):
        self.node, self.msgs, self.opts = node, msgs, opts
        self.sent = 0  # messages published so far, every pass
        self.pubs = {}
        for m in msgs:
            t = m.topic
            if t.name not in self.pubs:
                self.pubs[t.name] = node.create_publisher(
                    message_class(t.type), t.name, qos_from_dicts(t.offered_qos)
                )
        self.clock_pub = (
            node.create_publisher(Clock, contract.CLOCK, qos.STREAM)
            if opts.clock_hz is not None
            else None
        )

    @property
    def waits(self) -> list[str]:
        return list(self.pubs) if self.opts.wait_for == ("*",) else list(self.opts.wait_for)

    def wait_for_subscribers(self) -> bool:
        """Until the ``wait_for`` topics (or any topic) have a subscriber, or the timeout."""
        deadline = time.monotonic() + self.opts.wait_timeout_s
        waits = self.waits
        while time.monotonic() < deadline and not stop_requested():
            counts = {t: p.get_subscription_count() for t, p in self.pubs.items()}
            if all(counts.get(t, 0) > 0 for t in waits) if waits else any(counts.values()):
                return True
            rclpy.spin_once(self.node, timeout_sec=STOP_POLL_S)
        return False

    def play(self) -> int:
        """Play (again and again with ``loop``) until done or stopped; the number of
        messages sent."""
        self.play_once()
        while self.opts.loop and not stop_requested():
            self.play_once()
        deadline = time.monotonic() + ACK_TIMEOUT_S
        for pub in self.pubs.values():
            while not stop_requested() and time.monotonic() < deadline:
                if pub.wait_for_all_acked(Duration(seconds=STOP_POLL_S)):
                    break
        return self.sent

    def play_once(self) -> None:
        msgs, rate, clock_pub = self.msgs, self.opts.rate, self.clock_pub
        t0 = msgs[0].log_time_ns + round(self.opts.start_offset_s * 1e9)
        wall0 = time.monotonic()
        clock_period = 1.0 / self.opts.clock_hz if clock_pub else None
        next_clock = wall0
        step = STOP_POLL_S if clock_pub is None else min(clock_period / 4, STOP_POLL_S)
        for m in msgs:
            if m.log_time_ns < t0:
                continue
            due = wall0 + (m.log_time_ns - t0) * 1e-9 / rate
            while True:
                if stop_requested():
                    return
                now = time.monotonic()
                if clock_pub and now >= next_clock:
                    bag_ns = t0 + round((now - wall0) * rate * 1e9)
                    clock_pub.publish(Clock(clock=to_stamp(min(bag_ns, m.log_time_ns))))
                    next_clock += clock_period
                if now >= due:
                    break
                time.sleep(min(due - now, step))
            if clock_pub:
                clock_pub.publish(Clock(clock=to_stamp(m.log_time_ns)))
            self.pubs[m.topic.name].publish(m.data)
            self.sent += 1


def replay(bag: Path, opts: PlayOptions) -> int:
    """Play ``bag`` on a fresh node; the exit code (2 bad bag, 3 no subscriber, 0 played
    or stopped by SIGINT/SIGTERM). The stop handlers are the nodes' (``node_main``),
    installed before the bag is read; the caller's are put back at the end."""
    previous = {sig: signal.getsignal(sig) for sig in STOP_SIGNALS}
    install_stop_handlers()
    try:
        return _replay(bag, opts)
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)


WAITING = "while waiting for a subscriber"


def _stopped(what: str) -> int:
    print(f"{PROG}: stopped by a signal {what}", flush=True)
    return ExitCode.OK


def _replay(bag: Path, opts: PlayOptions) -> int:
    try:
        msgs, report = load(bag, opts)
    except BagError as e:
        print(f"{PROG}: {e}", file=sys.stderr)
        return ExitCode.USAGE
    if stop_requested():
        return _stopped("while reading the bag")
    if not msgs:
        print(f"{PROG}: nothing to play ({report.describe()})", file=sys.stderr)
        return ExitCode.USAGE
    if not report.complete:
        print(f"{PROG}: warning: {report.describe()}", file=sys.stderr)
    if report.metadata:
        print(f"{PROG}: warning: {report.metadata_warning()}", file=sys.stderr)
    init(["--ros-args"])
    node = player = None
    try:
        node = rclpy.create_node("hopper_replay")
        player = Player(node, msgs, opts)
        if not player.wait_for_subscribers():
            if stop_requested():
                return _stopped(WAITING)
            print(
                f"{PROG}: no subscriber within {opts.wait_timeout_s} s "
                f"on {player.waits or 'any replayed topic'}",
                file=sys.stderr,
            )
            return ExitCode.GRAPH_INCOMPLETE
        sent = player.play()
        if stop_requested():
            return _stopped(f"after {sent} messages")
        print(f"{PROG}: published {sent} messages on {len(player.pubs)} topics")
    except (KeyboardInterrupt, ExternalShutdownException, RCLError, NotInitializedException):
        # a spin or publish racing the context's shutdown by a stop signal
        if not stop_requested() and rclpy.ok():
            raise
        sent = player.sent if player is not None else 0
        return _stopped(f"after {sent} messages" if sent else WAITING)
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
    return ExitCode.OK


def parse_args(argv) -> tuple[Path, PlayOptions]:
    ap = OneLineParser(prog=PROG, description="Replay a recorded bag onto a live graph.")
    ap.add_argument("bag", type=Path, help="the bag to replay: a run directory or an .mcap")
    ap.add_argument("--rate", type=positive_float, default=1.0, help="playback speed factor (> 0)")
    ap.add_argument("--loop", action="store_true", help="play again from the start when done")
    ap.add_argument("--topics", nargs="*", default=[], help="topics to play (default all)")
    ap.add_argument(
        "--start-offset",
        type=float_in(0.0, MAX_OFFSET_S, "s"),
        default=0.0,
        help="start this many s of log time after the first played message",
    )
    ap.add_argument(
        "--clock",
        type=positive_float,
        nargs="?",
        const=100.0,
        default=None,
        metavar="HZ",
        help="publish /clock from the bag's time at HZ (default 100)",
    )
    ap.add_argument("--wait-for", nargs="*", default=[], help="topics needing a subscriber; *: all")
    ap.add_argument(
        "--wait-timeout", type=positive_float, default=30.0, help="s to wait for subscribers (> 0)"
    )
    a = ap.parse_args(argv)
    opts = PlayOptions(
        rate=a.rate,
        loop=a.loop,
        topics=tuple(a.topics),
        start_offset_s=a.start_offset,
        clock_hz=a.clock,
        wait_for=tuple(a.wait_for),
        wait_timeout_s=a.wait_timeout,
    )
    try:
        opts.check()
    except ValueError as e:
        ap.error(str(e))
    return a.bag, opts


def main(argv=None) -> int:
    bag, opts = parse_args(sys.argv[1:] if argv is None else argv)
    return replay(bag, opts)


if __name__ == "__main__":
    sys.exit(main())
