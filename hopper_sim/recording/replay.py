"""Replay a recorded bag onto a live graph, as ``ros2 bag play`` does:
``hopper-replay BAG [-r R] [-l] [--topics T ...] [--exclude-topics T ...]
[--start-offset S] [--playback-duration S] [-d S] [-p] [--clock [HZ]]
[--wait-for T ...|*] [--wait-timeout S]``. ``PlayOptions`` (``playback.py``) holds the
options, ``Player`` does the work (the command line only parses).

It plays at once, as ``ros2 bag play``: a subscriber that is not there yet misses what
is sent before it comes (a latched topic, transient local, is kept for it).
``--wait-for`` holds the first message until each named topic has a subscriber (one line
says so; ``--wait-timeout`` gives up, exit 3; for ever by default). ``--start-paused``
holds it until the ``/hopper_replay/resume`` service (std_srvs/srv/Trigger) is called.

Payloads are published as recorded (serialized CDR, no re-serialization), each topic with
the QoS its publishers offered when it was recorded, at the recorded timing scaled by
``--rate``, streamed from the bag through a bounded read-ahead queue (memory does not grow
with the bag). The timing is the bag's log time, as ``ros2 bag play``'s: ``--start-offset
S`` starts S seconds of log time after the first played message, whatever the messages'
header stamps (a recorder of a multi-process graph logs a message at its own clock when
it takes it: -0.3 to +0.65 s from the stamp, measured in 3 s trials). ``--clock``
publishes /clock from the bag's time (instead of the recorded /clock messages) so
use_sim_time nodes follow the replay.

SIGINT and SIGTERM stop it within ``STOP_POLL_S`` wherever it is (reading the bag,
waiting for a subscriber or a resume, between two messages however far apart, waiting
for the last acks): exit 130 (``ExitCode.INTERRUPTED``, as a shell's Ctrl-C), one line
saying how far it got. Before, ``--rate 1e-6`` waited between two messages through
SIGTERM (alive 16 s after ``timeout 8``).
"""

from __future__ import annotations

import argparse
import math
import signal
import sys
import time
from pathlib import Path

import rclpy
from rclpy._rclpy_pybind11 import RCLError
from rclpy.duration import Duration
from rclpy.exceptions import NotInitializedException
from rclpy.executors import ExternalShutdownException
from rosgraph_msgs.msg import Clock

from hopper_sim.common import contract
from hopper_sim.common.cli import OneLineParser, float_in, int_in, positive_float
from hopper_sim.common.contract import STOP_SIGNALS, ExitCode
from hopper_sim.common.ros_time import to_stamp
from hopper_sim.recording.bag_reader import BagError, BagTopic, ReadReport, bag_topics
from hopper_sim.recording.playback import MAX_OFFSET_S, READ_AHEAD, PlayOptions, ReadAhead
from hopper_sim.recording.playback import messages as played_messages
from hopper_sim.recording.ros_types import message_class, qos_from_dicts
from hopper_sim.ros import qos
from hopper_sim.ros.node_main import init, install_stop_handlers, stop_requested

PROG = "hopper-replay"
# The longest a wait goes without looking for a stop signal (s): each wait is cut into
# steps no longer than this (a sleep resumes after the handler has run, PEP 475).
STOP_POLL_S = 0.05
ACK_TIMEOUT_S = 5.0  # how long the end waits for the subscribers' acks (s)
RESUME_SERVICE = f"/{contract.REPLAY_NODE}/resume"

__all__ = ["PlayOptions", "Player", "load", "main", "replay"]


def load(bag: Path, opts: PlayOptions):
    """Every message ``opts`` plays, in a list, and the reader's report: for a look at a
    small bag (a test's). The player never loads a bag: it streams it (``ReadAhead``)."""
    report = ReadReport()
    return list(played_messages(bag, opts, report)), report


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


def replay(bag: Path, opts: PlayOptions) -> int:
    """Play ``bag`` on a fresh node; the exit code (2 bad bag or option, 3 no subscriber
    within the wait, 0 played, 130 stopped by SIGINT/SIGTERM). The stop handlers are the
    nodes' (``node_main``), installed before the bag is read; the caller's are put back
    at the end."""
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
    return ExitCode.INTERRUPTED


def _open(bag: Path, opts: PlayOptions):
    """A fresh stream of the bag and its first played message (None: nothing to play);
    BagError if the bag cannot be read at all."""
    stream = ReadAhead(bag, opts)
    try:
        while not stop_requested():
            try:
                return stream.next(STOP_POLL_S), stream
            except TimeoutError:
                continue
        return None, stream
    except BaseException:
        stream.close()
        raise


def _warn(report: ReadReport) -> None:
    if not report.complete:
        print(f"{PROG}: warning: {report.describe()}", file=sys.stderr)
    if report.metadata:
        print(f"{PROG}: warning: {report.metadata_warning()}", file=sys.stderr)


def _replay(bag: Path, opts: PlayOptions) -> int:
    try:
        first, stream = _open(bag, opts)
        topics = bag_topics(bag)
    except BagError as e:
        print(f"{PROG}: {e}", file=sys.stderr)
        return ExitCode.USAGE
    try:
        if stop_requested():
            return _stopped("while reading the bag")
        if first is None:
            print(f"{PROG}: nothing to play ({stream.report.describe()})", file=sys.stderr)
            return ExitCode.USAGE
        unknown = [t for t in opts.wait_for if t != "*" and not (t in topics and opts.plays(t))]
        if unknown:
            print(f"{PROG}: --wait-for {unknown[0]}: not a topic this replay plays",
                  file=sys.stderr)  # fmt: skip
            return ExitCode.USAGE
        return _play(bag, opts, topics, first, stream)
    except BagError as e:  # a later file of a split bag unreadable
        print(f"{PROG}: {e}", file=sys.stderr)
        return ExitCode.USAGE
    finally:
        stream.close()


def _play(bag: Path, opts: PlayOptions, topics: dict, first, stream: ReadAhead) -> int:
    init(["--ros-args"])
    node = player = None
    streams = [stream]

    def reopen():
        streams[-1].close()
        m, s = _open(bag, opts)
        streams.append(s)
        return m, s

    try:
        node = rclpy.create_node(contract.REPLAY_NODE)
        player = Player(node, topics, opts)
        if not player.wait_for_subscribers():
            if stop_requested():
                return _stopped(WAITING)
            print(f"{PROG}: no subscriber within {opts.wait_timeout_s:g} s on {player.waits}",
                  file=sys.stderr)  # fmt: skip
            return ExitCode.GRAPH_INCOMPLETE
        sent = player.play(first, stream, reopen)
        if stop_requested():
            return _stopped(f"after {sent} messages")
        _warn(stream.report)
        print(f"{PROG}: published {sent} messages on {len(player.pubs)} topics")
    except (KeyboardInterrupt, ExternalShutdownException, RCLError, NotInitializedException):
        # a spin or publish racing the context's shutdown by a stop signal
        if not stop_requested() and rclpy.ok():
            raise
        sent = player.sent if player is not None else 0
        return _stopped(f"after {sent} messages" if sent else WAITING)
    finally:
        for s in streams[1:]:
            s.close()
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
    return ExitCode.OK


# ---------------------------------------------------------------------- the command line


def seconds_or_forever(text: str) -> float:
    """A time in s > 0, or 'inf' / 0 / a negative number: for ever (as ros2 bag play's
    -1)."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number (or inf)") from None
    if math.isnan(value):
        raise argparse.ArgumentTypeError(f"{text!r} is not a number (or inf)")
    return math.inf if value <= 0 else value


class _Words(argparse.Action):
    """``nargs="+"`` words extending a list (``--topics a b --topics c``), each use
    remembered in order: a bag given after one is taken back from its words
    (``_take_bag``)."""

    def __call__(self, parser, namespace, values, option_string=None):
        setattr(namespace, self.dest, [*(getattr(namespace, self.dest) or []), *values])
        uses = getattr(namespace, "word_uses", None) or []
        namespace.word_uses = [*uses, (self.dest, option_string, len(values))]


def _take_bag(ap: argparse.ArgumentParser, a: argparse.Namespace) -> None:
    """``--topics /a /b BAG``: the list option took the bag as its last word. The bag is
    the last word of the latest use whose last word is an existing path, else of the
    latest one whose last word is not an absolute topic name, else of the latest use;
    what is left of that use must hold a word."""
    uses = getattr(a, "word_uses", None) or []
    if a.bag is not None or not uses:
        return
    ends, pick = [], None
    at = {dest: 0 for dest, _, _ in uses}
    for dest, _opt, n in uses:
        at[dest] += n
        ends.append(at[dest] - 1)  # the index of this use's last word in its list
    last_words = [getattr(a, dest)[end] for (dest, _, _), end in zip(uses, ends, strict=True)]
    for looks_like_bag in (lambda w: Path(w).exists(), lambda w: not w.startswith("/")):
        pick = next((i for i in reversed(range(len(uses))) if looks_like_bag(last_words[i])), pick)
        if pick is not None:
            break
    pick = len(uses) - 1 if pick is None else pick
    dest, opt, n = uses[pick]
    words = getattr(a, dest)
    a.bag = Path(words.pop(ends[pick]))
    if n == 1:
        ap.error(f"{opt} needs at least one word before the bag {a.bag}")


def parser() -> argparse.ArgumentParser:
    ap = OneLineParser(
        prog=PROG,
        description="Replay a recorded bag onto a live graph, as ros2 bag play.",
    )
    ap.add_argument(
        "bag",
        nargs="?",
        type=Path,
        help="bag directory or .mcap (before or after the options)",
    )
    ap.add_argument(
        "-r", "--rate", type=positive_float, default=1.0, help="playback speed factor (> 0)"
    )
    ap.add_argument("-l", "--loop", action="store_true", help="play again from the start when done")
    words = dict(nargs="+", action=_Words, default=[], metavar="TOPIC")
    ap.add_argument("--topics", help="topics to play ([]: all)", **words)
    ap.add_argument("--exclude-topics", help="topics never played", **words)
    _timing_options(ap)
    _start_options(ap, words)
    return ap


def _timing_options(ap: argparse.ArgumentParser) -> None:
    ap.add_argument(
        "--start-offset",
        type=float_in(0.0, MAX_OFFSET_S, "s"),
        default=0.0,
        metavar="S",
        help="start this many s of log time after the first played message",
    )
    ap.add_argument(
        "--playback-duration",
        type=seconds_or_forever,
        default=math.inf,
        metavar="S",
        help="play this many s of log time (inf, 0 or < 0: to the end)",
    )
    ap.add_argument(
        "-d",
        "--delay",
        type=float_in(0.0, 1e6, "s"),
        default=0.0,
        metavar="S",
        help="s of wall time to sleep before each pass",
    )
    ap.add_argument(
        "--read-ahead-queue-size",
        type=int_in(1, 10**7),
        default=READ_AHEAD,
        metavar="N",
        help="messages read ahead of the player",
    )


def _start_options(ap: argparse.ArgumentParser, words: dict) -> None:
    """What the replay waits for before its first message, and its /clock."""
    ap.add_argument(
        "-p",
        "--start-paused",
        action="store_true",
        help=f"wait for the {RESUME_SERVICE} service (std_srvs/srv/Trigger) first",
    )
    ap.add_argument(
        "--clock",
        type=positive_float,
        nargs="?",
        const=100.0,
        default=None,
        metavar="HZ",
        help="publish /clock from the bag's time at HZ (100 if "
        "given without HZ; none: the recorded /clock is played)",
    )
    ap.add_argument(
        "--wait-for",
        help="topics needing a subscriber before the first message "
        "(*: every played topic; []: no wait)",
        **words,
    )
    ap.add_argument(
        "--wait-timeout",
        type=seconds_or_forever,
        default=math.inf,
        metavar="S",
        help="s to wait for --wait-for's subscribers, then exit 3 (inf, 0 or < 0: for ever)",
    )


def parse_args(argv) -> tuple[Path, PlayOptions]:
    ap = parser()
    a = ap.parse_args(argv)
    _take_bag(ap, a)
    if a.bag is None:
        ap.error("the following arguments are required: bag")
    opts = PlayOptions(
        rate=a.rate,
        loop=a.loop,
        topics=tuple(a.topics),
        exclude_topics=tuple(a.exclude_topics),
        start_offset_s=a.start_offset,
        playback_duration_s=a.playback_duration,
        clock_hz=a.clock,
        wait_for=tuple(a.wait_for),
        wait_timeout_s=a.wait_timeout,
        delay_s=a.delay,
        start_paused=a.start_paused,
        read_ahead=a.read_ahead_queue_size,
    )
    try:
        opts.check()
    except ValueError as e:
        ap.error(str(e))
    return Path(a.bag), opts


def main(argv=None) -> int:
    bag, opts = parse_args(sys.argv[1:] if argv is None else argv)
    return replay(bag, opts)


if __name__ == "__main__":
    sys.exit(main())
