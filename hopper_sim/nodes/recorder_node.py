"""Recorder and live analysis node: records the graph's topics into a rosbag2 MCAP bag
(serialized payloads as they arrive) and publishes the running trial metrics.

Thin adapter over ``recording.recorder_core`` (what is written when, the padding, the
batches, the live metrics, the write-error state), ``bag_writer`` (the file format) and
``trial_metrics`` (the metrics, shared with the offline analysis). Topics are discovered
from the graph as they appear; each is subscribed raw with a QoS compatible with all its
publishers. Chunks are flushed every ``flush_period_s`` of wall time; SIGINT/SIGTERM
drain what the subscriptions still hold, then finish the bag and metadata.yaml.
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

from hopper_interfaces_msgs.msg import TrialMetrics
from hopper_sim.analysis.trial_metrics import TrialMetrics as Metrics
from hopper_sim.common import contract
from hopper_sim.nodes.recorder_params import RECORDER_SPECS, TopicFilter
from hopper_sim.recording.bag_writer import BagWriter, TopicInfo
from hopper_sim.recording.recorder_core import RecorderCore
from hopper_sim.recording.ros_types import message_class, new_topics, qos_from_dicts
from hopper_sim.ros import qos
from hopper_sim.ros.intra_process import ComposableNode, IntraProcess
from hopper_sim.ros.node_main import run_node
from hopper_sim.ros.node_params import fail_parameter, node_parameters

EXIT_WRITE_FAILED = contract.ExitCode.WRITE_FAILED


class RecorderNode(ComposableNode):
    def __init__(self, intra: IntraProcess | None = None):
        super().__init__(contract.RECORDER_NODE, intra=intra)
        self.log = self.get_logger()
        p = self.p = node_parameters(self, RECORDER_SPECS)
        try:
            self.wanted = TopicFilter.from_params(p)
        except re.error as e:
            fail_parameter(self, f"parameter 'topics_regex'/'exclude_regex': bad regex: {e}")
        writer = self._make_writer(p)
        self._clock_handle = self.get_clock().handle  # one clock for the node's life
        self.pub_metrics = (
            self.create_publisher(TrialMetrics, contract.TRIAL_METRICS, qos.STREAM)
            if p["publish_metrics"]
            else None
        )
        self.core = RecorderCore(
            writer,
            Metrics(),
            publish_metrics=None if self.pub_metrics is None else self.pub_metrics.publish,
            now_ns=self._now_ns,
            sim_time_active=lambda: self.get_clock().ros_time_is_active,
        )
        self.subs = {}
        # the subscriptions the middleware delivers to (composed: those the process does
        # not deliver itself), which a wake-up takes from: looking at every subscription
        # at each message cost ~3 % of a composed trial
        self.middleware: list[tuple[str, object]] = []
        wall = Clock(clock_type=ClockType.STEADY_TIME)
        self.create_timer(p["discovery_period_s"], self.discover, clock=wall)
        self.create_timer(p["flush_period_s"], self.core.flush, clock=wall)
        self.discover()

    def _make_writer(self, p: dict) -> BagWriter:
        custom = {}
        for item in p["custom_data"]:
            key, sep, value = item.partition("=")
            if not sep or not key:
                fail_parameter(self, f"parameter 'custom_data': '{item}' is not key=value")
            custom[key.strip()] = value.strip()
        try:
            return BagWriter(
                p["bag_path"],
                compression=p["compression"],
                max_file_bytes=p["max_bag_size_bytes"],
                max_file_duration_ns=round(p["max_bag_duration_s"] * 1e9),
                custom_data=custom,
            )
        except (FileExistsError, OSError) as e:
            fail_parameter(self, f"parameter 'bag_path' = {p['bag_path']!r}: {e}")

    @property
    def writer(self) -> BagWriter:
        return self.core.writer

    @property
    def write_error(self) -> str:
        """The one line saying why the bag could not be written, or ""."""
        return self.core.write_error

    # ------------------------------------------------------------------ topics
    def discover(self) -> None:
        core = self.core
        for topic, type_name, offered, type_hash in new_topics(self, self.subs, self.wanted):
            try:
                if not core.add_topic(TopicInfo(topic, type_name, offered, type_hash)):
                    return  # the bag cannot be written: the node is stopping
                cls = message_class(type_name)
            except (LookupError, ImportError, AttributeError) as e:
                self.log.warning(f"not recording {topic} ({type_name}): {e}")
                self.subs[topic] = None
                continue
            composed = self.composes(topic)
            callback = core.on_delivered if composed else self.on_wake
            sub = self.subs[topic] = self.create_subscription(
                cls,
                topic,
                partial(callback, topic),  # a C call, no Python frame of its own
                qos_from_dicts(offered, keep_all=True),
                raw=True,
            )
            if not composed:  # delivered by the middleware
                self.middleware.append((topic, sub))
                core.take_middleware = self._take_middleware  # composed: after a delivery
            elif topic == contract.CLOCK and self.get_clock().ros_time_is_active:
                # sim time, set only by the /clock the process delivers, which this node
                # now sees too: read once per /clock, not once per message
                core.clock_per_delivery = True
            self.log.info(f"recording {topic} [{type_name}]")

    # ------------------------------------------------------------------ messages
    def on_wake(self, topic: str, data: bytes) -> None:
        """The executor's callback: this message, then every message any subscription
        already holds. One executor round costs ~0.2 ms a message here (a wait set built
        and waited on per message); a take from a ready subscription is a fraction of it,
        so a recorder behind its publishers catches up in one wake-up."""
        self.core.on_message(topic, data, self._now_ns())
        self._take_middleware()

    def _take_middleware(self) -> None:
        core = self.core
        progress = bool(self.middleware)
        while progress and not core.write_error:
            progress = False
            for name, sub in self.middleware:  # composed: none, or a stranger's topics
                with sub.handle:  # rclpy's executor takes the same way (_take_subscription)
                    got = sub.handle.take_message(sub.msg_type, True)
                if got is not None:
                    core.on_message(name, got[0], self._now_ns())
                    progress = True

    def _now_ns(self) -> int:
        """The node's clock (sim time in the graph), ns: what ``get_clock().now()`` reads,
        without building a ``Time`` object (1.8 us against 4.0 us, ~20 times a period)."""
        handle = self._clock_handle
        with handle:
            return handle.get_now().nanoseconds

    def close(self) -> int | None:
        """Finish the bag; EXIT_WRITE_FAILED (after one line on stderr) if it could not
        be written, up to its close."""
        path = self.core.close()
        if path is None:
            # on stderr, one line: the bag is as far as its last flushed chunk
            print(
                f"{contract.RECORDER_NODE}: {self.core.write_error}; what was flushed can be "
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

    core = r.core

    def on_signal(signum, _frame):
        if core.stop_requested is None:
            core.stop_requested = time.monotonic()

    for sig in contract.STOP_SIGNALS:
        signal.signal(sig, on_signal)
    executor = SingleThreadedExecutor()
    executor.add_node(r)
    while rclpy.ok():
        executor.spin_once(timeout_sec=0.05)
        if core.stop_requested is not None:
            now = time.monotonic()
            idle = now - max(core.last_message, core.stop_requested)
            if core.write_error or idle >= DRAIN_IDLE_S or now - core.stop_requested >= DRAIN_MAX_S:
                break
    executor.shutdown(timeout_sec=1.0)
    return EXIT_WRITE_FAILED if core.write_error else contract.ExitCode.OK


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
