"""What ``hopper-replay`` plays, without rclpy: its options (``PlayOptions``) and the
bag's messages streamed in log-time order through a bounded read-ahead queue
(``ReadAhead``), as ``ros2 bag play`` reads (its ``--read-ahead-queue-size``).

Why a stream: a 250 s trial's bag is ~96,000 messages; loaded whole before the first
one went out, a replay's memory grew with the bag (a 1,700 s bag's messages as Python
objects are hundreds of MiB) and nothing was published while it read. The stream holds
at most ``read_ahead`` messages and the chunk being decoded (1 MiB compressed).
"""

from __future__ import annotations

import math
import queue
import threading
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

from hopper_sim.common import contract
from hopper_sim.recording.bag_reader import BagMessage, ReadReport, read_bag

MAX_OFFSET_S = 9.2e9  # a bag's times are int64 ns: an offset beyond them is no offset
READ_AHEAD = 1000  # messages read ahead of the player (``ros2 bag play``'s default)
FOREVER = math.inf  # a wait or a duration without an end


@dataclass(frozen=True)
class PlayOptions:
    """How to play a bag.

    rate: playback speed factor (> 0); loop: play again from the start when done;
    topics: topics to play (empty: all); exclude_topics: topics never played;
    start_offset_s: skip the messages logged less than this after the first played one
    (s of log time); playback_duration_s: play this much log time from there (s; inf:
    to the end); clock_hz: publish /clock from the bag's time at this rate (Hz; None: the
    recorded /clock is played as it is); wait_for: topics that need a subscriber before
    sending ("*": every replayed topic; empty: no wait, as ``ros2 bag play``);
    wait_timeout_s: how long to wait for them (s; inf: for ever); delay_s: wall time to
    sleep before each pass (s); start_paused: wait for the ``~/resume`` service before
    the first message; read_ahead: messages read ahead of the player.
    """

    rate: float = 1.0
    loop: bool = False
    topics: tuple[str, ...] = ()
    exclude_topics: tuple[str, ...] = ()
    start_offset_s: float = 0.0
    playback_duration_s: float = FOREVER
    clock_hz: float | None = None
    wait_for: tuple[str, ...] = ()
    wait_timeout_s: float = FOREVER
    delay_s: float = 0.0
    start_paused: bool = False
    read_ahead: int = READ_AHEAD

    def check(self) -> None:
        """ValueError naming the first option out of its range."""
        clock = 1.0 if self.clock_hz is None else self.clock_hz
        if not (0 < self.rate < math.inf and 0 < clock < math.inf):
            raise ValueError("--rate and --clock must be finite and > 0")
        if not 0 <= self.start_offset_s <= MAX_OFFSET_S:
            raise ValueError(f"--start-offset must lie in [0, {MAX_OFFSET_S:g}] s")
        if not (self.wait_timeout_s > 0 and self.playback_duration_s > 0):
            raise ValueError("--wait-timeout and --playback-duration must be > 0 (or inf)")
        if not (0 <= self.delay_s < math.inf and self.read_ahead >= 1):
            raise ValueError("--delay must be finite and >= 0, --read-ahead-queue-size >= 1")

    def plays(self, topic: str) -> bool:
        """Whether messages of ``topic`` are played (the recorded /clock not with
        ``clock_hz``: the replay publishes its own)."""
        if self.clock_hz is not None and topic == contract.CLOCK:
            return False
        return (not self.topics or topic in self.topics) and topic not in self.exclude_topics


def messages(bag: str | Path, opts: PlayOptions, report: ReadReport) -> Iterator[BagMessage]:
    """The bag's messages that ``opts`` plays, in log-time order, one at a time."""
    for m in read_bag(bag, report):
        if opts.plays(m.topic.name):
            yield m


_END = object()  # the stream's end, put by the reader thread


class ReadAhead:
    """``messages(bag, opts, report)`` read on a thread into a queue of at most
    ``opts.read_ahead`` messages; iterate it in the player. An error of the reader
    (``BagError``) is raised where the player takes the next message. ``close()`` stops
    the thread (a full queue is left within ``POLL_S``); the report is final once the
    stream has ended."""

    POLL_S = 0.05

    def __init__(self, bag: str | Path, opts: PlayOptions, report: ReadReport | None = None):
        self.report = report if report is not None else ReadReport()
        self._source = messages(bag, opts, self.report)
        self._queue: queue.Queue = queue.Queue(maxsize=opts.read_ahead)
        self._closed = threading.Event()
        self._thread = threading.Thread(target=self._read, name="read-ahead", daemon=True)
        self._thread.start()

    def _read(self) -> None:
        try:
            for m in self._source:
                if not self._put(m):
                    return
            self._put(_END)
        except Exception as e:  # handed to the player, raised there
            self._put(e)

    def _put(self, item) -> bool:
        while not self._closed.is_set():
            try:
                self._queue.put(item, timeout=self.POLL_S)
                return True
            except queue.Full:
                continue
        return False

    def next(self, timeout_s: float) -> BagMessage | None:
        """The next message; None at the end of the stream. TimeoutError if none came
        within ``timeout_s`` (the caller looks for a stop and asks again)."""
        try:
            item = self._queue.get(timeout=timeout_s)
        except queue.Empty:
            raise TimeoutError from None
        if item is _END:
            self._queue.put(_END)  # the end stays the end
            return None
        if isinstance(item, Exception):
            raise item
        return item

    def close(self) -> None:
        self._closed.set()
        self._thread.join()
        self._source.close()

    def __enter__(self) -> ReadAhead:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def load(bag: Path, opts: PlayOptions):
    """Every message ``opts`` plays, in a list, and the reader's report: for a look at a
    small bag (a test's). The player never loads a bag: it streams it (``ReadAhead``)."""
    report = ReadReport()
    return list(messages(bag, opts, report)), report
