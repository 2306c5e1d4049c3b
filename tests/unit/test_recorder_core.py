"""The recorder's rules without ROS: composed deliveries wait in a batch and a middleware
message never overtakes them; payloads are stored padded as Fast DDS carries them; under
sim time a delivery is logged at its /clock; the live metrics go out once per reading and
at the end; a full disk is one line, stops the writing and abandons the bag."""

from __future__ import annotations

import errno

import pytest
from geometry_msgs.msg import Point

from hopper_interfaces_msgs.msg import AsmState, GoalDistance, TrialMetrics, TrialStatus
from hopper_sim.analysis.trial_metrics import TrialMetrics as Metrics
from hopper_sim.common import contract
from hopper_sim.recording.bag_reader import read_bag
from hopper_sim.recording.bag_writer import BagWriter, TopicInfo
from hopper_sim.recording.recorder_core import BATCH_MESSAGES, RecorderCore, padded
from hopper_sim.wire.cdr import HEADER_FIELDS, encoder, field_names, reader

READ_METRICS = reader(TrialMetrics, field_names(TrialMetrics))
_HEADER = len(HEADER_FIELDS)
TIP = "/hopper/tip_state"


class FakeWriter:
    """What the core does to a bag: its calls, in order; ``fail_after`` writes, an
    ENOSPC (a full disk)."""

    dir = "/bags/run"

    def __init__(self, fail_after: int | None = None):
        self.calls: list[tuple] = []
        self.fail_after = fail_after
        self.abandoned = False

    def _use(self, call: tuple) -> None:
        if self.fail_after is not None and len(self.calls) >= self.fail_after:
            raise OSError(errno.ENOSPC, "No space left on device")
        self.calls.append(call)

    def add_topic(self, info) -> None:
        self._use(("add_topic", info.name))

    def write(self, topic: str, data: bytes, log_time_ns: int) -> None:
        self._use(("write", topic, data, log_time_ns))

    def write_many(self, messages: list) -> None:
        self._use(("write_many", list(messages)))

    def flush(self) -> None:
        self._use(("flush",))

    def close(self):
        self._use(("close",))
        return "/bags/run"

    def abandon(self) -> None:
        self.abandoned = True


class Clocks:
    """The node's clock (ns, moved by the test) and how often it was read; a wall clock."""

    def __init__(self):
        self.ns, self.reads, self.sim = 0, 0, True
        self.wall = 50.0

    def now_ns(self) -> int:
        self.reads += 1
        return self.ns


def core_of(writer, clocks=None, published=None) -> RecorderCore:
    clocks = clocks or Clocks()
    return RecorderCore(
        writer,
        Metrics(),
        publish_metrics=None if published is None else published.append,
        now_ns=clocks.now_ns,
        sim_time_active=lambda: clocks.sim,
        monotonic=lambda: clocks.wall,
    )


def goal(stamp_ns: int, distance_m: float) -> bytes:
    m = GoalDistance(goal=Point(x=1.0, y=1.0), distance_m=distance_m)
    m.header.stamp.sec, m.header.stamp.nanosec = divmod(stamp_ns, 1_000_000_000)
    return encoder(GoalDistance)(m)


def status(stamp_ns: int, phase: int) -> bytes:
    m = TrialStatus(phase=phase, reason="r")
    m.header.stamp.sec, m.header.stamp.nanosec = divmod(stamp_ns, 1_000_000_000)
    return encoder(TrialStatus)(m)


def basin(stamp_ns: int, b: int) -> bytes:
    m = AsmState(nearest_attractor=b)
    m.header.stamp.sec, m.header.stamp.nanosec = divmod(stamp_ns, 1_000_000_000)
    return encoder(AsmState)(m)


def test_payloads_are_stored_padded_to_four_bytes_as_between_processes():
    assert padded(b"\x00\x01\x00\x00abcdef") == b"\x00\x01\x00\x00abcdef\0\0"
    aligned = b"\x00\x01\x00\x00abcd"
    assert padded(aligned) is aligned  # nothing copied when nothing is missing
    w = FakeWriter()
    core = core_of(w)
    core.on_message(TIP, b"12345", 7)
    assert w.calls == [("write", TIP, b"12345\0\0\0", 7)]


def test_deliveries_wait_in_a_batch_and_a_middleware_message_never_overtakes_them():
    w = FakeWriter()
    clocks = Clocks()
    core = core_of(w, clocks)
    clocks.ns = 10
    core.on_delivered(TIP, b"a" * 8)
    core.on_delivered(TIP, b"b" * 8)
    assert w.calls == [] and core.received == 2  # waiting
    core.on_message("/stranger", b"c" * 4, 11)  # the batch first: the order of arrival
    assert w.calls == [
        ("write_many", [(TIP, b"a" * 8, 10), (TIP, b"b" * 8, 10)]),
        ("write", "/stranger", b"c" * 4, 11),
    ]
    core.on_delivered(TIP, b"d" * 8)
    core.flush()  # the flush timer: what waits, then the chunk
    assert w.calls[2:] == [("write_many", [(TIP, b"d" * 8, 10)]), ("flush",)]
    for _ in range(BATCH_MESSAGES):
        core.on_delivered(TIP, b"e" * 8)
    assert len(w.calls) == 5 and len(w.calls[4][1]) == BATCH_MESSAGES  # written when full
    core.on_delivered(TIP, b"f" * 8)
    assert core.close() == "/bags/run"  # what waits, before the close
    assert w.calls[5:] == [("write_many", [(TIP, b"f" * 8, 10)]), ("close",)]


def test_under_sim_time_a_delivery_is_logged_at_its_clock_which_is_read_once():
    w = FakeWriter()
    clocks = Clocks()
    core = core_of(w, clocks)
    core.clock_per_delivery = True  # the node saw its /clock composed, sim time on
    clocks.ns = 50_000_000
    core.on_delivered(contract.CLOCK, b"c" * 8)
    clocks.ns = 99  # the clock is not read again until the next /clock
    core.on_delivered(TIP, b"t" * 8)
    core.on_delivered(contract.POSE, b"p" * 8)
    assert clocks.reads == 1
    clocks.sim = False  # sim time switched off: every message reads the clock again
    clocks.ns = 60_000_000
    core.on_delivered(contract.CLOCK, b"c" * 8)
    clocks.ns = 61_000_000
    core.on_delivered(TIP, b"t" * 8)
    core.write_batch()
    times = [t for _topic, _data, t in w.calls[0][1]]
    assert times == [50_000_000] * 3 + [60_000_000, 61_000_000] and clocks.reads == 3


def test_composed_deliveries_take_the_middleware_subscriptions_after_them():
    w = FakeWriter()
    core = core_of(w)
    taken = []
    core.on_delivered(TIP, b"a" * 8)
    core.take_middleware = lambda: taken.append(len(core._batch))
    core.on_delivered(TIP, b"b" * 8)
    assert taken == [2]  # after the delivery was queued


def test_live_metrics_once_per_new_reading_and_at_the_end():
    published: list[bytes] = []
    core = core_of(FakeWriter(), published=published)
    core.on_message(contract.GOAL_DISTANCE, goal(0, 1.5), 0)
    core.on_delivered(contract.GOAL_DISTANCE, goal(50_000_000, 0.5))
    core.on_message(contract.GOAL_DISTANCE, goal(50_000_000, 0.5), 1)  # a re-sent reading
    core.on_message(contract.ASM_STATE, basin(0, 0), 2)
    core.on_message(contract.ASM_STATE, basin(50_000_000, 1), 3)
    core.on_message(
        contract.TRIAL_STATUS, status(50_000_000, int(contract.Phase.RUNNING)), 4
    )  # nothing
    assert len(published) == 2
    core.on_message(contract.TRIAL_STATUS, status(100_000_000, int(contract.Phase.FINISHED)), 5)
    core.on_message(contract.TRIAL_STATUS, status(100_000_000, int(contract.Phase.FINISHED)), 6)
    assert len(published) == 3  # the end, once
    fields = field_names(TrialMetrics)
    last = dict(zip(fields, READ_METRICS(published[-1]), strict=True))
    assert (last["header.stamp.sec"], last["header.stamp.nanosec"]) == (0, 100_000_000)
    assert last["readings"] == 2 and last["switches"] == 1 and not last["unstable"]
    assert last["mean_distance_m"] == pytest.approx(1.0) and last["min_distance_m"] == 0.5
    first = dict(zip(fields, READ_METRICS(published[0]), strict=True))
    assert first["distance_m"] == 1.5 and first["readings"] == 1


def test_without_a_publisher_the_metrics_are_kept_not_sent():
    core = core_of(FakeWriter())
    core.on_message(contract.GOAL_DISTANCE, goal(0, 2.0), 0)
    assert core.metrics.readings == 1


def test_a_full_disk_is_one_line_stops_the_writing_and_abandons_the_bag():
    w = FakeWriter(fail_after=2)
    clocks = Clocks()
    core = core_of(w, clocks)
    assert core.add_topic(TopicInfo(TIP, "hopper_interfaces_msgs/msg/TipState", [], ""))
    core.on_message(TIP, b"a" * 8, 1)
    assert core.stop_requested is None and core.received == 1
    clocks.wall = 51.0
    core.on_message(TIP, b"b" * 8, 2)  # the disk is full
    assert core.write_error == "disk full while recording /bags/run: No space left on device"
    assert core.stop_requested == 51.0 and core.received == 1
    core.on_delivered(TIP, b"c" * 8)  # nothing more is taken or written
    core.on_message(TIP, b"d" * 8, 3)
    core.flush()
    assert core.received == 1 and len(w.calls) == 2 and core._batch == []
    assert not core.add_topic(TopicInfo("/x", "std_msgs/msg/String", [], ""))
    assert core.close() is None and w.abandoned


def test_a_bag_that_cannot_be_closed_is_a_write_error():
    w = FakeWriter(fail_after=0)
    core = core_of(w)
    assert core.close() is None and core.write_error.startswith("disk full") and w.abandoned


def test_recorded_through_the_real_writer_in_order_and_padded(tmp_path):
    writer = BagWriter(tmp_path / "bag", compression="none")
    clocks = Clocks()
    core = core_of(writer, clocks)
    for topic in (TIP, "/stranger"):
        core.add_topic(TopicInfo(topic, "std_msgs/msg/String", [], ""))
    clocks.ns = 5
    core.on_delivered(TIP, b"\x00\x01\x00\x00abc")
    core.on_message("/stranger", b"\x00\x01\x00\x00abcd", 6)
    clocks.ns = 7
    core.on_delivered(TIP, b"\x00\x01\x00\x00xyzxy")
    path = core.close()
    got = [(m.topic.name, m.log_time_ns, m.data) for m in read_bag(path)]
    assert got == [
        (TIP, 5, b"\x00\x01\x00\x00abc\0"),
        ("/stranger", 6, b"\x00\x01\x00\x00abcd"),
        (TIP, 7, b"\x00\x01\x00\x00xyzxy\0\0\0"),
    ]
    assert core.received == 3 and not core.write_error


def test_the_kept_topics_bytes_are_what_the_bag_holds_in_its_order(tmp_path):
    """``keep``: the messages of those topics as written (padded), in the bag's order,
    deliveries and middleware messages alike; the others and nothing else."""
    writer = BagWriter(tmp_path / "bag", compression="none")
    core = core_of(writer)
    core.keep = frozenset({contract.GOAL_DISTANCE, "/stranger"})
    for topic in (TIP, contract.GOAL_DISTANCE, "/stranger"):
        core.add_topic(TopicInfo(topic, "std_msgs/msg/String", [], ""))
    core.on_delivered(contract.GOAL_DISTANCE, goal(0, 1.5))
    core.on_delivered(TIP, b"\x00\x01\x00\x00abc")
    core.on_message("/stranger", b"\x00\x01\x00\x00ab", 6)  # after what waits
    for k in range(1, BATCH_MESSAGES + 3):  # a full batch, then a part at the close
        core.on_delivered(contract.GOAL_DISTANCE, goal(k, 1.5))
    assert core.close() is not None
    bag = [(m.topic.name, m.data) for m in read_bag(tmp_path / "bag")]
    assert core.kept == [(t, d) for t, d in bag if t in core.keep]
    assert len(core.kept) == BATCH_MESSAGES + 4 and core.kept[1][0] == "/stranger"
    assert core.metrics.readings == BATCH_MESSAGES + 3  # the live metrics as before
