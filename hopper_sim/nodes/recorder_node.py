"""Recorder and live analysis node: records the graph's topics into a rosbag2 MCAP bag
(serialized payloads as they arrive) and publishes the running trial metrics.

Thin adapter over ``bag_writer`` (the file format) and ``trial_metrics`` (the metrics,
shared with the offline analysis). Topics are discovered from the graph as they appear;
each is subscribed raw with a QoS compatible with all its publishers. Chunks are flushed
every ``flush_period_s`` of wall time; SIGINT/SIGTERM drain what the subscriptions still
hold, then finish the bag and metadata.yaml.
"""

from __future__ import annotations

import re
import signal
import sys
import time
from functools import partial

import rclpy
from rclpy.clock import Clock, ClockType
from rclpy.executors import SingleThreadedExecutor

from hopper_interfaces_msgs.msg import AsmState, GoalDistance, TrialMetrics, TrialStatus
from hopper_sim.analysis.trial_metrics import TrialMetrics as Metrics
from hopper_sim.common import contract, qos
from hopper_sim.common.cdr import HEADER_FIELDS, packer, reader
from hopper_sim.common.intra_process import ComposableNode, IntraProcess
from hopper_sim.common.node_main import run_node
from hopper_sim.common.node_params import fail_parameter, node_parameters
from hopper_sim.common.ros_time import NS_PER_S
from hopper_sim.nodes.recorder_params import RECORDER_SPECS, TopicFilter
from hopper_sim.recording.bag_writer import BagWriter, TopicInfo
from hopper_sim.recording.ros_types import message_class, new_topics, qos_from_dicts

# The live metrics' fields, read from the bytes (~1 us; deserialize_message ~10-17 us)
_STAMP = HEADER_FIELDS[:2]
READ_GOAL = reader(GoalDistance, [*_STAMP, "distance_m"])
READ_BASIN = reader(AsmState, [*_STAMP, "nearest_attractor"])
READ_PHASE = reader(TrialStatus, [*_STAMP, "phase"])
PACK_METRICS = packer(TrialMetrics, [
    *HEADER_FIELDS, "distance_m", "mean_distance_m", "min_distance_m", "readings", "switches",
    "unstable",
])  # fmt: skip
EXIT_WRITE_FAILED = 5
_LIVE = frozenset({contract.GOAL_DISTANCE, contract.ASM_STATE, contract.TRIAL_STATUS})
# Composed: delivered messages written once this many wait (or at each flush, and at
# the end): ~0.2 s of a composed trial's every stream, ~60 KB
BATCH_MESSAGES = 2000


def _padded(data: bytes) -> bytes:
    """The payload as the middleware carries it between processes. Fast DDS pads every
    payload with zeros to a multiple of 4 there; within one process (Fast DDS's own
    delivery, or composed) a message patched into a template arrives as it was built,
    unpadded. Stored in the wire form, a replay recorded again, or the same trial
    composed, gives the same bytes."""
    if len(data) % 4:
        return bytes(data) + b"\0" * (-len(data) % 4)
    return data


class RecorderNode(ComposableNode):
    def __init__(self, intra: IntraProcess | None = None):
        super().__init__(contract.RECORDER_NODE, intra=intra)
        self.log = self.get_logger()
        p = self.p = node_parameters(self, RECORDER_SPECS)
        try:
            self.wanted = TopicFilter.from_params(p)
        except re.error as e:
            fail_parameter(self, f"parameter 'topics_regex'/'exclude_regex': bad regex: {e}")
        custom = {}
        for item in p["custom_data"]:
            key, sep, value = item.partition("=")
            if not sep or not key:
                fail_parameter(self, f"parameter 'custom_data': '{item}' is not key=value")
            custom[key.strip()] = value.strip()
        try:
            self.writer = BagWriter(
                p["bag_path"],
                compression=p["compression"],
                max_file_bytes=p["max_bag_size_bytes"],
                max_file_duration_ns=round(p["max_bag_duration_s"] * 1e9),
                custom_data=custom,
            )
        except (FileExistsError, OSError) as e:
            fail_parameter(self, f"parameter 'bag_path' = {p['bag_path']!r}: {e}")
        self.metrics = Metrics()
        self._clock_handle = self.get_clock().handle  # one clock for the node's life
        self.pub_metrics = (
            self.create_publisher(TrialMetrics, contract.TRIAL_METRICS, qos.STREAM)
            if p["publish_metrics"]
            else None
        )
        self.subs = {}
        # the subscriptions the middleware delivers to (composed: those the process does
        # not deliver itself), which a wake-up takes from: looking at every subscription
        # at each message cost ~3 % of a composed trial
        self.middleware: list[tuple[str, object]] = []
        self._clock_per_delivery = False  # on_delivered: the clock read once per /clock
        self._delivered_at: int | None = None  # ... and what it read, ns
        # composed: delivered messages waiting for the writer, (topic, CDR, log time ns)
        self._batch: list[tuple[str, bytes, int]] = []
        self.received = 0
        self.last_message = time.monotonic()
        self.stop_requested: float | None = None  # monotonic time of SIGINT/SIGTERM
        self.write_error = ""  # the one line saying why the bag could not be written
        wall = Clock(clock_type=ClockType.STEADY_TIME)
        self.create_timer(p["discovery_period_s"], self.discover, clock=wall)
        self.create_timer(p["flush_period_s"], self.flush, clock=wall)
        self.discover()

    # ------------------------------------------------------------------ topics
    def discover(self) -> None:
        for topic, type_name, offered, type_hash in new_topics(self, self.subs, self.wanted):
            info = TopicInfo(topic, type_name, offered, type_hash)
            try:
                if not self._writing(self.writer.add_topic, info):
                    return  # the bag cannot be written: the node is stopping
                cls = message_class(type_name)
            except (LookupError, ImportError, AttributeError) as e:
                self.log.warning(f"not recording {topic} ({type_name}): {e}")
                self.subs[topic] = None
                continue
            composed = self.composes(topic)
            callback = self.on_delivered if composed else self.on_wake
            sub = self.subs[topic] = self.create_subscription(
                cls,
                topic,
                partial(callback, topic),  # a C call, no Python frame of its own
                qos_from_dicts(offered, keep_all=True),
                raw=True,
            )
            if not composed:  # delivered by the middleware
                self.middleware.append((topic, sub))
            elif topic == contract.CLOCK and self.get_clock().ros_time_is_active:
                # sim time, set only by the /clock the process delivers, which this node
                # now sees too: read once per /clock, not once per message
                self._clock_per_delivery = True
            self.log.info(f"recording {topic} [{type_name}]")

    # ------------------------------------------------------------------ messages
    def on_wake(self, topic: str, data: bytes) -> None:
        """The executor's callback: this message, then every message any subscription
        already holds. One executor round costs ~0.2 ms a message here (a wait set built
        and waited on per message); a take from a ready subscription is a fraction of it,
        so a recorder behind its publishers catches up in one wake-up."""
        self.on_message(topic, data, self._now_ns())
        self._take_middleware()

    def on_delivered(self, topic: str, data: bytes) -> None:
        """Composed: a message the process delivers. Logged at the node's clock: under
        sim time that moves only with a delivered /clock (its time source gets it just
        before this node does), so it is read once per /clock (the same log times, ~1 us
        a message less of ~4). Written in batches (``write_batch``): ~1 us a message less
        again than one write each, the live metrics still taken at once. Then the
        middleware subscriptions (a stranger's topics), if any."""
        now = self._delivered_at
        if now is None or topic == contract.CLOCK:
            now = self._now_ns()
            if topic == contract.CLOCK and self._clock_per_delivery:
                # sim time switched off since (a parameter): read at every message again
                self._clock_per_delivery = self.get_clock().ros_time_is_active
            self._delivered_at = now if self._clock_per_delivery else None
        if self.write_error:
            return
        batch = self._batch
        batch.append((topic, _padded(data), now))
        self.received += 1
        if topic in _LIVE:
            self._live(topic, data)
        if len(batch) >= BATCH_MESSAGES:
            self.write_batch()
        if self.middleware:
            self._take_middleware()

    def _take_middleware(self) -> None:
        progress = bool(self.middleware)
        while progress and not self.write_error:
            progress = False
            for name, sub in self.middleware:  # composed: none, or a stranger's topics
                with sub.handle:  # rclpy's executor takes the same way (_take_subscription)
                    got = sub.handle.take_message(sub.msg_type, True)
                if got is not None:
                    self.on_message(name, got[0], self._now_ns())
                    progress = True

    def on_message(self, topic: str, data: bytes, log_time_ns: int) -> None:
        """A message from the middleware: written now (after what waits in the batch, so
        the bag keeps the order of arrival), then its live metrics."""
        if self._batch:
            self.write_batch()
        if self.write_error:
            return
        try:  # _writing's work inline (~20 times a control period)
            self.writer.write(topic, _padded(data), log_time_ns)
        except OSError as e:
            self._write_failed(e)
            return
        self.received += 1
        self.last_message = time.monotonic()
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

    def write_batch(self) -> None:
        """Write the delivered messages that wait (composed), in order."""
        batch, self._batch = self._batch, []
        if batch and self._writing(self.writer.write_many, batch):
            self.last_message = time.monotonic()

    def flush(self) -> None:
        """The flush timer's: what waits, then the open chunk to the file."""
        self.write_batch()
        self._writing(self.writer.flush)

    def _now_ns(self) -> int:
        """The node's clock (sim time in the graph), ns: what ``get_clock().now()`` reads,
        without building a ``Time`` object (1.8 us against 4.0 us, ~20 times a period)."""
        handle = self._clock_handle
        with handle:
            return handle.get_now().nanoseconds

    def _writing(self, fn, *args) -> bool:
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
        self.stop_requested = self.stop_requested or time.monotonic()

    def publish_metrics(self, stamp_ns: int) -> None:
        """The live metrics, stamped ``stamp_ns`` (sim ns): as CDR bytes packed from the
        values (~0.3 us against ~5 us for the message object and its packing; once a
        control period)."""
        if self.pub_metrics is None:
            return
        m = self.metrics
        sec, nsec = divmod(stamp_ns, NS_PER_S)
        self.pub_metrics.publish(
            PACK_METRICS(
                sec, nsec, "world", m.distance_m, m.mean_distance_m, m.min_distance_m,
                m.readings, m.switches, m.unstable,
            )
        )  # fmt: skip

    def close(self) -> int | None:
        """Finish the bag; EXIT_WRITE_FAILED (after one line on stderr) if it could not
        be written, up to its close."""
        self.write_batch()
        if not self.write_error:
            try:
                path = self.writer.close()
            except OSError as e:  # the footer or metadata.yaml could not be written
                self._write_failed(e)
        if self.write_error:
            self.writer.abandon()
            # on stderr, one line: the bag is as far as its last flushed chunk
            print(
                f"{contract.RECORDER_NODE}: {self.write_error}; what was flushed can be "
                f"recovered with hopper-bag recover",
                file=sys.stderr,
                flush=True,
            )
            self.destroy_node()
            return EXIT_WRITE_FAILED
        # on stderr, not the ROS logger: close() also runs after rclpy has shut down
        print(
            f"{contract.RECORDER_NODE}: bag closed: {path} "
            f"({sum(self.writer.counts.values())} messages, "
            f"cpu {time.process_time():.2f} s)",
            file=sys.stderr,
            flush=True,
        )
        self.destroy_node()
        return None


DRAIN_IDLE_S = 0.3  # after a stop signal: no message for this long = the backlog is drained
DRAIN_MAX_S = 10.0  # ... but never longer than this (the graph runner allows 15 s)


def spin_and_drain(r: RecorderNode) -> int:
    """Spin until SIGINT/SIGTERM, then go on taking what the subscriptions still hold
    (a recorder behind its publishers has a backlog when the simulator has already
    ended) until they have been idle for DRAIN_IDLE_S: a stopped trial keeps everything
    the publishers sent. rclpy's own signal handlers are off for this node (run_node),
    since they would shut the context down, and the backlog with it, at once."""

    def on_signal(signum, _frame):
        if r.stop_requested is None:
            r.stop_requested = time.monotonic()

    signal.signal(signal.SIGINT, on_signal)
    signal.signal(signal.SIGTERM, on_signal)
    executor = SingleThreadedExecutor()
    executor.add_node(r)
    while rclpy.ok():
        executor.spin_once(timeout_sec=0.05)
        if r.stop_requested is not None:
            now = time.monotonic()
            idle = now - max(r.last_message, r.stop_requested)
            if r.write_error or idle >= DRAIN_IDLE_S or now - r.stop_requested >= DRAIN_MAX_S:
                break
    executor.shutdown(timeout_sec=1.0)
    return EXIT_WRITE_FAILED if r.write_error else 0


def main() -> int:
    return run_node(
        contract.RECORDER_NODE,
        RecorderNode,
        spin_and_drain,
        RecorderNode.close,
        signal_handlers=False,
    )


if __name__ == "__main__":
    sys.exit(main())
