"""One replay (``hopper-replay``): the bag opened and streamed, a fresh node and its
``Player``, the stop handlers, the one-line errors and the exit code (2 bad bag or option,
3 no subscriber within the wait, 0 played, 130 stopped by SIGINT/SIGTERM, one line saying
how far it got).
"""

from __future__ import annotations

import signal
import sys
from pathlib import Path

import rclpy
from rclpy._rclpy_pybind11 import RCLError
from rclpy.exceptions import NotInitializedException
from rclpy.executors import ExternalShutdownException

from hopper_sim.common import contract
from hopper_sim.common.contract import STOP_SIGNALS, ExitCode
from hopper_sim.recording.bag_reader import BagError, ReadReport, bag_topics
from hopper_sim.recording.playback import PlayOptions, ReadAhead
from hopper_sim.recording.player import PROG, STOP_POLL_S, Player
from hopper_sim.ros.node_main import init, install_stop_handlers, stop_requested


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
