"""The recorder's rules without rclpy: what is written when, in which form, and the live
metrics (``nodes.recorder_node`` feeds it the messages and gives it its clocks).

- a message from the middleware is written at once, after the composed deliveries that
  wait (the bag keeps the order of arrival); a delivered one (composed) waits in a batch,
  written once ``BATCH_MESSAGES`` wait, at each flush and at the end;
- every payload is stored as Fast DDS carries it between processes (``padded``);
- a composed delivery under sim time is logged at the time of the last /clock delivered;
- the goal distance, the ASM state and the trial status feed the live metrics
  (``analysis.trial_metrics.TrialMetrics``, given as ``metrics``), published once per new
  reading and at the trial's end;
- the messages of the topics in ``keep`` are also kept (``kept``: topic and bytes, in the
  bag's order, as written): a campaign's worker reads its trial's summary from them as
  the trial ends, without reading the bag back;
- the first OS error writing the bag (a full disk) is kept as one line
  (``write_error``), asks the node to stop (``stop_requested``) and ends the writing: what
  was flushed before stays readable (``hopper-bag recover``).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from pathlib import Path

from hopper_interfaces_msgs.msg import AsmState, GoalDistance, TrialMetrics, TrialStatus
from hopper_sim.common import contract
from hopper_sim.common.contract import WORLD_FRAME
from hopper_sim.common.ros_time import NS_PER_S
from hopper_sim.recording.bag_writer import BagWriter, TopicInfo
from hopper_sim.wire.cdr import HEADER_FIELDS, packer, reader

# The live metrics' fields, read from the bytes (~1 us; deserialize_message ~10-17 us)
_STAMP = HEADER_FIELDS[:2]
READ_GOAL = reader(GoalDistance, [*_STAMP, "distance_m"])
READ_BASIN = reader(AsmState, [*_STAMP, "nearest_attractor"])
READ_PHASE = reader(TrialStatus, [*_STAMP, "phase"])
PACK_METRICS = packer(TrialMetrics, [
    *HEADER_FIELDS, "distance_m", "mean_distance_m", "min_distance_m", "readings", "switches",
    "unstable",
])  # fmt: skip
_LIVE = frozenset({contract.GOAL_DISTANCE, contract.ASM_STATE, contract.TRIAL_STATUS})
# Composed: delivered messages written once this many wait (or at each flush, and at
# the end): ~0.2 s of a composed trial's every stream, ~60 KB
BATCH_MESSAGES = 2000


def padded(data: bytes) -> bytes:
    """The payload as the middleware carries it between processes. Fast DDS pads every
    payload with zeros to a multiple of 4 there; within one process (Fast DDS's own
    delivery, or composed) a message patched into a template arrives as it was built,
    unpadded. Stored in the wire form, a replay recorded again, or the same trial
    composed, gives the same bytes."""
    if len(data) % 4:
        return bytes(data) + b"\0" * (-len(data) % 4)
    return data


class RecorderCore:
    """One bag's recording and the trial's live metrics.

    Args:
        writer: the bag (a ``BagWriter``).
        metrics: the live metrics (a ``TrialMetrics`` of ``analysis.trial_metrics``).
        publish_metrics: sends a ``TrialMetrics`` message's CDR bytes (None: not sent).
        now_ns: the node's clock, ns (sim time in the graph): the log times.
        sim_time_active: whether ``now_ns`` is sim time (it then moves only with /clock).
        monotonic: the wall clock, s.
    """

    def __init__(
        self,
        writer: BagWriter,
        metrics,
        publish_metrics: Callable[[bytes], None] | None = None,
        now_ns: Callable[[], int] = time.time_ns,
        sim_time_active: Callable[[], bool] = lambda: False,
        monotonic: Callable[[], float] = time.monotonic,
    ):
        self.writer, self.metrics = writer, metrics
        self.publish_metrics_cdr = publish_metrics
        self.now_ns, self.sim_time_active, self.monotonic = now_ns, sim_time_active, monotonic
        # composed: the middleware subscriptions' takes, run after each delivery (a
        # stranger's topics), or None
        self.take_middleware: Callable[[], None] | None = None
        self.clock_per_delivery = False  # on_delivered: the clock read once per /clock
        self._delivered_at: int | None = None  # ... and what it read, ns
        # composed: delivered messages waiting for the writer, (topic, CDR, log time ns)
        self._batch: list[tuple[str, bytes, int]] = []
        self.received = 0
        self.last_message = monotonic()
        self.stop_requested: float | None = None  # monotonic time of a stop (or error)
        self.write_error = ""  # the one line saying why the bag could not be written
        # the topics whose written messages are kept too, and those (topic, CDR bytes), in
        # the bag's order: a filter per batch (~0.1 ms a 2,000), nothing per message
        self.keep: frozenset[str] = frozenset()
        self.kept: list[tuple[str, bytes]] = []

    def on_delivered(self, topic: str, data: bytes) -> None:
        """Composed: a message the process delivers. Logged at the node's clock: under
        sim time that moves only with a delivered /clock (its time source gets it just
        before this node does), so it is read once per /clock (the same log times, ~1 us
        a message less of ~4). Written in batches (``write_batch``): ~1 us a message less
        again than one write each, the live metrics still taken at once. Then the
        middleware subscriptions (a stranger's topics), if any."""
        now = self._delivered_at
        if now is None or topic == contract.CLOCK:
            now = self.now_ns()
            if topic == contract.CLOCK and self.clock_per_delivery:
                # sim time switched off since (a parameter): read at every message again
                self.clock_per_delivery = self.sim_time_active()
            self._delivered_at = now if self.clock_per_delivery else None
        if self.write_error:
            return
        batch = self._batch
        batch.append((topic, padded(data), now))
        self.received += 1
        if topic in _LIVE:
            self._live(topic, data)
        if len(batch) >= BATCH_MESSAGES:
            self.write_batch()
        take = self.take_middleware
        if take is not None:
            take()

    def on_message(self, topic: str, data: bytes, log_time_ns: int) -> None:
        """A message from the middleware: written now (after what waits in the batch, so
        the bag keeps the order of arrival), then its live metrics."""
        if self._batch:
            self.write_batch()
        if self.write_error:
            return
        data = padded(data)
        try:  # writing's work inline (~20 times a control period)
            self.writer.write(topic, data, log_time_ns)
        except OSError as e:
            self._write_failed(e)
            return
        if topic in self.keep:
            self.kept.append((topic, data))
        self.received += 1
        self.last_message = self.monotonic()
        if topic in _LIVE:
            self._live(topic, data)

    def _live(self, topic: str, data: bytes) -> None:
        """The live metrics' part of a goal distance, ASM state or trial status."""
        if topic == contract.GOAL_DISTANCE:
            sec, nsec, distance_m = READ_GOAL(data)
            if self.metrics.on_distance(sec * NS_PER_S + nsec, distance_m):
                self.publish_metrics(sec * NS_PER_S + nsec)
        elif topic == contract.ASM_STATE:
            sec, nsec, basin = READ_BASIN(data)
            self.metrics.on_basin(sec * NS_PER_S + nsec, basin)
        elif topic == contract.TRIAL_STATUS:
            sec, nsec, phase = READ_PHASE(data)
            was = self.metrics.ended
            self.metrics.on_status(phase, sec * NS_PER_S + nsec)
            if self.metrics.ended and not was:
                self.publish_metrics(self.metrics.end_ns)

    def publish_metrics(self, stamp_ns: int) -> None:
        """The live metrics, stamped ``stamp_ns`` (sim ns): as CDR bytes packed from the
        values (~0.3 us against ~5 us for the message object and its packing; once a
        control period)."""
        if self.publish_metrics_cdr is None:
            return
        m = self.metrics
        sec, nsec = divmod(stamp_ns, NS_PER_S)
        self.publish_metrics_cdr(
            PACK_METRICS(
                sec, nsec, WORLD_FRAME, m.distance_m, m.mean_distance_m, m.min_distance_m,
                m.readings, m.switches, m.unstable,
            )
        )  # fmt: skip

    def add_topic(self, info: TopicInfo) -> bool:
        """A topic into the bag; False if the bag cannot be written."""
        return self.writing(self.writer.add_topic, info)

    def write_batch(self) -> None:
        """Write the delivered messages that wait (composed), in order."""
        batch, self._batch = self._batch, []
        if batch and self.writing(self.writer.write_many, batch):
            self.last_message = self.monotonic()
            keep = self.keep
            if keep:
                self.kept.extend((t, data) for t, data, _ in batch if t in keep)

    def flush(self) -> None:
        """The flush timer's: what waits, then the open chunk to the file."""
        self.write_batch()
        self.writing(self.writer.flush)

    def writing(self, fn, *args) -> bool:
        """Run a write of the bag; on an OS error (a full disk) note one line and stop:
        what was flushed before stays readable (``hopper-bag recover``)."""
        if self.write_error:
            return False
        try:
            fn(*args)
            return True
        except OSError as e:
            self._write_failed(e)
            return False

    def _write_failed(self, e: OSError) -> None:
        self.write_error = f"{BagWriter.failure(e)} while recording {self.writer.dir}: {e.strerror}"
        self.stop_requested = self.stop_requested or self.monotonic()

    def close(self) -> Path | None:
        """Finish the bag: its path, or None if it could not be written up to its close
        (``write_error`` says why; the files are left as far as their last flushed
        chunk)."""
        self.write_batch()
        path = None
        if not self.write_error:
            try:
                path = self.writer.close()
            except OSError as e:  # the footer or metadata.yaml could not be written
                self._write_failed(e)
        if self.write_error:
            self.writer.abandon()
            return None
        return path
