"""A trial's nodes composed into one process (hopper_sim.launch.composed): the same bag as
the multi-process graph, byte for byte; the intra-process delivery it rests on; the
canonical CDR form the recorder stores."""

from __future__ import annotations

import random
import re
import subprocess
import sys
import time

import numpy as np
import pytest
import yaml
from conftest import wait_for
from process_helpers import DEMO, exit_codes, run_to_end

from hopper_sim.common import contract
from hopper_sim.common.contract import Composition
from hopper_sim.recording.bag_check import Verdict, check
from hopper_sim.recording.bag_reader import read_bag


def _run(tmp_path, composition: Composition, overrides: dict) -> dict:
    from hopper_sim.launch.trial_runner import TrialSpec

    run = tmp_path / composition.value
    spec = TrialSpec(run_dir=run, controller="asm", overrides=overrides, composition=composition)
    codes, _ = run_to_end(spec)  # asserts the trial finished
    assert set(codes.values()) == {0}, codes
    assert check(run).verdict is Verdict.OK
    topics: dict[str, list[bytes]] = {}
    for m in read_bag(run):
        topics.setdefault(m.topic.name, []).append(m.data)
    meta = yaml.safe_load((run / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    described = {
        t["topic_metadata"]["name"]: (t["topic_metadata"]["type"], t["message_count"])
        for t in meta["topics_with_message_count"]
    }
    return {"codes": codes, "topics": topics, "described": described}


def test_a_composed_trial_records_the_same_messages_byte_for_byte(tmp_path):
    """The same seed in both compositions: every topic of the contract, the same messages
    in the same order, the same bytes (padding included), the same types and counts. But
    the recorder's own live metrics: as processes, which of a reading's goal distance and
    final status reaches the recorder first varies from run to run (two writers), and its
    last metrics count that reading or not; composed, the order is fixed."""
    overrides = {"sim": {"duration_s": 5.0}, "asm": {"seed": 3, "sigma": 150.0}}
    apart = _run(tmp_path, Composition.PROCESSES, overrides)
    together = _run(tmp_path, Composition.COMPOSED, overrides)
    assert set(apart["codes"]) == {"sim", "asm", "recorder"}
    assert set(together["codes"]) == {contract.COMPOSED_PROCESS}
    assert set(apart["topics"]) == set(contract.GRAPH_TOPICS)
    assert together["described"] == apart["described"]
    for topic, messages in apart["topics"].items():
        if topic == contract.TRIAL_METRICS:
            assert len(together["topics"][topic]) == len(messages)
            continue
        assert together["topics"][topic] == messages, topic
    assert len(apart["topics"][contract.TIP_STATE]) == 500  # the streams are in it too
    _check_packed_fields(together["topics"], sigma=150.0)


def _check_packed_fields(topics: dict[str, list[bytes]], sigma: float) -> None:
    """The messages packed from their values (status, metrics, command, ASM state) say
    what their fields mean: each field against another message or the trial's settings,
    so a value packed into the wrong field fails here."""
    from rclpy.serialization import deserialize_message

    import hopper_interfaces_msgs.msg as hm
    from hopper_sim.common.ros_time import stamp_ns

    def read(topic, cls):
        return [deserialize_message(d, cls) for d in topics[topic]]

    goals = {
        stamp_ns(g.header.stamp): g.distance_m
        for g in read(contract.GOAL_DISTANCE, hm.GoalDistance)
    }
    states = read(contract.ASM_STATE, hm.AsmState)
    commands = {stamp_ns(c.header.stamp): c for c in read(contract.ROTOR_COMMAND, hm.RotorCommand)}
    assert len(states) == len(commands) == len(goals)  # every reading answered
    for st in states:
        ns = stamp_ns(st.header.stamp)
        cmd = commands[ns]
        assert (st.header.frame_id, cmd.header.frame_id, cmd.controller) == (
            "motor",
            "motor",
            contract.ASM_NODE,
        )
        assert st.distance_m == goals[ns] and st.sigma == sigma
        assert list(st.attractors_rad_s) == [27.5, 42.5]
        assert st.activity == pytest.approx(1.0 / goals[ns])  # A = k / d, k = 1
        assert cmd.omega_rad_s == pytest.approx(min(max(st.omega_rad_s, 0.0), 100.0))
        assert st.nearest_attractor == int(st.omega_rad_s > 35.0)  # the wells' boundary
        assert abs(st.noise_rad_s2) < 6 * sigma and st.noise_rad_s2 != 0.0
    status = read(contract.TRIAL_STATUS, hm.TrialStatus)
    for s in status:
        assert s.header.frame_id == "world"
        assert s.sim_time_s == pytest.approx(stamp_ns(s.header.stamp) / 1e9)
    running = [s for s in status if s.phase == hm.TrialStatus.PHASE_RUNNING]
    assert [s.commands_applied for s in running] == list(range(len(running)))
    assert {s.reason for s in running} == {""}
    assert status[-1].phase == hm.TrialStatus.PHASE_FINISHED and "duration" in status[-1].reason
    metrics = read(contract.TRIAL_METRICS, hm.TrialMetrics)
    by_stamp = sorted(goals)
    for m in metrics[:-1]:
        taken = [goals[t] for t in by_stamp if t <= stamp_ns(m.header.stamp)]
        assert m.header.frame_id == "world" and m.readings == len(taken)
        assert (m.distance_m, m.min_distance_m) == (taken[-1], min(taken))
        assert m.mean_distance_m == pytest.approx(sum(taken) / len(taken))
        assert not m.unstable and m.switches >= 0


def test_bad_node_lists_are_one_line():
    bad = ("asm,recorder", "sim,asm,constant", "sim,sim,asm", "sim,foxglove,asm", "sim,recorder")
    for nodes in bad:
        out = subprocess.run(
            [sys.executable, "-m", contract.COMPOSED_MODULE, "--nodes", nodes],
            capture_output=True, text=True, timeout=60,
        )  # fmt: skip
        assert out.returncode == 2 and len(out.stderr.strip().splitlines()) == 1, out.stderr
        assert "Traceback" not in out.stderr and "--nodes" in out.stderr


# ---------------------------------------------------------------- intra-process delivery
@pytest.fixture
def context(graph):
    """An rclpy context of this process on the test graph's leased domain."""
    import rclpy
    from rclpy.context import Context

    ctx = Context()
    rclpy.init(context=ctx, domain_id=graph.domain_id)
    try:
        yield ctx
    finally:
        rclpy.try_shutdown(context=ctx)


def _pose(frame: str, x: float):
    from geometry_msgs.msg import PoseStamped

    m = PoseStamped()
    m.header.frame_id = frame
    m.pose.position.x = x
    return m


def test_a_composed_trial_in_real_time(tmp_path):
    """--realtime composed: the controller answers every period, paced by the wall clock."""
    run = tmp_path / "rt"
    out = subprocess.run(
        [*DEMO, "--realtime", "--rtf", "4", "--duration", "4", "--composition", "composed",
         "--bag", str(run), "--quiet"],
        capture_output=True, text=True, timeout=120,
    )  # fmt: skip
    assert out.returncode == 0, out.stderr
    applied = int(re.search(r"commands applied (\d+)", out.stdout).group(1))
    assert applied >= 70, out.stdout  # 80 periods of 0.05 s; a late first one or two
    assert exit_codes(out.stdout) == {contract.COMPOSED_PROCESS: 0}


def test_intra_process_delivery_is_deferred_ordered_and_canonical(context):
    """Nothing arrives before ``flush``; then in publishing order, what a callback publishes
    after what was queued; a typed subscription gets the published object itself (as with
    rclcpp's intra-process delivery, a message is not changed once published), a raw one
    the canonical bytes of the message as it was when published, even if its publisher
    reuses it; a subscription made later gets nothing sent before it."""
    from geometry_msgs.msg import PoseStamped
    from rclpy.serialization import serialize_message

    from hopper_sim.ros.intra_process import ComposableNode, IntraProcess
    from hopper_sim.wire.cdr_canonical import canonical

    intra = IntraProcess(["/a", "/b"])
    a = ComposableNode("a", intra=intra, context=context)
    b = ComposableNode("b", intra=intra, context=context)
    got = []
    pub_a = a.create_publisher(PoseStamped, "/a", 10)
    pub_b = b.create_publisher(PoseStamped, "/b", 10)

    def relay(m):
        got.append(("b<-a", m.pose.position.x))
        pub_b.publish(_pose("relay", m.pose.position.x + 100))

    b.create_subscription(PoseStamped, "/a", relay, 10)
    b.create_subscription(PoseStamped, "/a", lambda d: got.append(("raw", d)), 10, raw=True)
    a.create_subscription(PoseStamped, "/b", lambda m: got.append(("a<-b", m.pose.position.x)), 10)
    first, second = _pose("world", 1.0), _pose("world", 2.0)
    pub_a.publish(first)
    pub_a.publish(second)
    assert got == []
    intra.flush()
    assert [g for g in got if g[0] != "raw"] == [
        ("b<-a", 1.0), ("b<-a", 2.0), ("a<-b", 101.0), ("a<-b", 102.0)
    ]  # fmt: skip
    raws = [g[1] for g in got if g[0] == "raw"]
    assert raws == [canonical(serialize_message(m), PoseStamped) for m in (first, second)]
    got.clear()
    reused = _pose("world", 3.0)
    expected_raw = canonical(serialize_message(reused), PoseStamped)
    pub_a.publish(reused)
    reused.pose.position.x = 4.0  # a publisher reusing its message (the body markers do)
    intra.flush()
    assert [g[1] for g in got if g[0] == "raw"] == [expected_raw]
    got.clear()
    b.create_subscription(PoseStamped, "/a", lambda m: got.append(("late", m)), 10)
    intra.flush()
    assert got == []  # volatile: the late subscription has nothing from before it
    for node in (a, b):
        node.destroy_node()


def test_latched_topics_reach_later_subscriptions_and_outside_nodes_get_copies(context):
    """A transient-local publisher's last message reaches a subscription made after it, once;
    a node outside the composition receives the topic over the middleware, the latched
    message too, published before it existed; the composition's own subscription gets no
    second copy."""
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.node import Node
    from std_msgs.msg import String

    from hopper_sim.ros import qos
    from hopper_sim.ros.intra_process import ComposableNode, IntraProcess

    intra = IntraProcess([contract.ROBOT_DESCRIPTION, contract.POSE])
    sim = ComposableNode("composed_sim", intra=intra, context=context)
    inside = ComposableNode("composed_peer", intra=intra, context=context)
    outside = Node("outsider", context=context)  # a plain node: a middleware subscriber
    urdf = sim.create_publisher(String, contract.ROBOT_DESCRIPTION, qos.LATCHED)
    urdf.publish(String(data="<robot/>"))
    seen, heard = [], []
    inside.create_subscription(String, contract.ROBOT_DESCRIPTION, seen.append, qos.LATCHED)
    assert [m.data for m in seen] == ["<robot/>"]
    intra.flush()
    assert len(seen) == 1
    volatile = []  # a volatile subscription gets nothing of before it, as in DDS
    inside.create_subscription(String, contract.ROBOT_DESCRIPTION, volatile.append, 10)
    intra.flush()
    assert volatile == []
    from geometry_msgs.msg import PoseStamped

    pose_pub = sim.create_publisher(PoseStamped, contract.POSE, qos.STREAM)
    inner = []
    inside.create_subscription(PoseStamped, contract.POSE, inner.append, qos.STREAM)
    outside.create_subscription(PoseStamped, contract.POSE, heard.append, qos.STREAM)
    ex = SingleThreadedExecutor(context=context)
    for node in (outside, sim):
        ex.add_node(node)

    def matched() -> bool:  # the publisher counts outside subscribers by its matched events
        ex.spin_once(timeout_sec=0.05)
        return pose_pub.outside == 1

    wait_for(matched, 20, "the outside subscriber's matched event")
    late = []  # outside, after the robot description went out: its matched event sends it
    outside.create_subscription(String, contract.ROBOT_DESCRIPTION, late.append, qos.LATCHED)
    for i in range(5):
        pose_pub.publish(_pose("world", float(i)))
    intra.flush()
    deadline = time.monotonic() + 20
    while (len(heard) < 5 or not late) and time.monotonic() < deadline:
        ex.spin_once(timeout_sec=0.05)
    assert [m.pose.position.x for m in heard] == [0.0, 1.0, 2.0, 3.0, 4.0]
    assert [m.pose.position.x for m in inner] == [0.0, 1.0, 2.0, 3.0, 4.0]
    assert [m.data for m in late] == ["<robot/>"] and len(seen) == 1
    ex.shutdown()
    for node in (sim, inside, outside):
        node.destroy_node()


# ---------------------------------------------------------------- canonical CDR
def test_canonical_cdr_is_what_the_middleware_carries():
    """rclpy's serialization made canonical: a known layout (an empty sequence of doubles
    holds its count only, where rclpy's size estimate gives it 8 bytes more), a packed
    message's zero padding, any message read back as it was, a length that is a multiple
    of 4, idempotent."""
    from rclpy.serialization import deserialize_message, serialize_message
    from sensor_msgs.msg import JointState
    from visualization_msgs.msg import Marker, MarkerArray

    import hopper_interfaces_msgs.msg as hm
    from hopper_sim.wire.cdr import field_names, packer
    from hopper_sim.wire.cdr_canonical import canonical

    js = JointState(name=["a"], position=[1.0])
    js.header.frame_id = "ab"
    raw = serialize_message(js)
    assert len(raw) == 60  # the estimate: 8 bytes for each empty sequence of doubles
    assert canonical(raw, JointState).hex() == (
        "00010000" "0000000000000000" "03000000" "61620000" "01000000" "02000000" "61000000"
        "01000000" "000000000000f03f" "00000000" "00000000"
    )  # fmt: skip
    pack_tip = packer(hm.TipState, field_names(hm.TipState))
    ours = pack_tip(123, 456_789_012, "world", 1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0)
    tip = deserialize_message(ours, hm.TipState)
    assert canonical(serialize_message(tip), hm.TipState) == ours + bytes(-len(ours) % 4)
    rng = random.Random(11)
    for _ in range(30):
        marker = Marker(
            ns="n" * rng.randint(0, 9), id=rng.randint(-5, 5), text="t" * rng.randint(0, 5)
        )
        marker.points = [hm.TipState().position for _ in range(rng.randint(0, 4))]
        marker.header.frame_id = "f" * rng.randint(0, 7)
        asm = hm.AsmState(attractors_rad_s=[rng.uniform(0, 60) for _ in range(rng.randint(0, 4))])
        asm.header.frame_id = "m" * rng.randint(0, 7)
        for msg in (MarkerArray(markers=[marker] * rng.randint(0, 3)), asm):
            c = canonical(serialize_message(msg), type(msg))
            assert len(c) % 4 == 0 and canonical(c, type(msg)) == c
            assert deserialize_message(c, type(msg)) == msg


def test_the_fast_encoder_and_reader_agree_with_rclpy():
    """``cdr.encoder``: for every message type of the graph it packs, with random values,
    strings and sequences of random lengths, the bytes are rclpy's serialization made
    canonical; ``cdr.reader`` reads each field back as ``deserialize_message`` does;
    ``cdr.packer`` packs those values into the same bytes; a type it cannot pack (sequences
    of messages) gets no encoder and goes through rclpy."""
    from geometry_msgs.msg import PoseStamped
    from rclpy.serialization import deserialize_message, serialize_message
    from rosgraph_msgs.msg import Clock
    from sensor_msgs.msg import Imu, JointState
    from std_msgs.msg import ColorRGBA, Empty
    from tf2_msgs.msg import TFMessage

    import hopper_interfaces_msgs.msg as hm
    from hopper_sim.wire.cdr import encoder, field_names, packer, reader
    from hopper_sim.wire.cdr_canonical import canonical

    rng = random.Random(5)

    def text() -> str:
        return "".join(rng.choice("abcé") for _ in range(rng.randint(0, 9)))

    def fill(msg):
        for name, kind in msg.get_fields_and_field_types().items():
            value = getattr(msg, name)
            if hasattr(value, "get_fields_and_field_types"):
                fill(value)
            elif kind == "string":
                setattr(msg, name, text())
            elif kind in ("double", "float"):
                setattr(msg, name, float(np.float32(rng.uniform(-1e3, 1e3))))
            elif kind.startswith("double["):  # a fixed array (a covariance)
                n = int(kind[len("double[") : -1])
                setattr(msg, name, [rng.uniform(-9, 9) for _ in range(n)])
            elif kind == "boolean":
                setattr(msg, name, rng.random() < 0.5)
            elif kind.startswith("sequence<double"):
                setattr(msg, name, [rng.uniform(-9, 9) for _ in range(rng.randint(0, 4))])
            elif kind.startswith("sequence<string"):
                setattr(msg, name, [text() for _ in range(rng.randint(0, 3))])
            elif kind.startswith(("uint", "int")):
                bits = int(kind.removeprefix("u").removeprefix("int"))
                lo = 0 if kind.startswith("u") else -(2 ** (bits - 1))
                setattr(msg, name, rng.randint(lo, lo + 2**bits - 1))
        return msg

    types = [hm.GoalDistance, hm.TrialStatus, hm.AsmState, hm.RotorState, hm.RotorCommand,
             hm.TrialMetrics, hm.TipState, Clock, PoseStamped, Imu, ColorRGBA]  # fmt: skip
    for cls in types:
        encode = encoder(cls)
        assert encode is not None, cls
        for _ in range(40):
            msg = fill(cls())
            assert encode(msg) == canonical(serialize_message(msg), cls), cls
            fields = field_names(cls)
            values = reader(cls, fields)(serialize_message(msg))
            back = deserialize_message(encode(msg), cls)
            for field_name, value in zip(fields, values, strict=True):
                want = back
                for part in field_name.split("."):
                    want = getattr(want, part)
                want = tuple(want) if not isinstance(want, str | int | float | bool) else want
                assert value == want, (cls, field_name)
            assert packer(cls, fields)(*values) == encode(msg), cls
    assert encoder(TFMessage) is None and encoder(JointState) is None  # strings in sequences
    assert encoder(Empty) is None  # its one hidden byte: rclpy's, made canonical
    with pytest.raises(TypeError):
        packer(TFMessage, [])
    with pytest.raises(RuntimeError):  # the caller's order is not the type's
        packer(hm.RotorCommand, ["header.stamp.sec", "header.stamp.nanosec", "header.frame_id",
                                 "controller", "omega_rad_s"])  # fmt: skip
    assert canonical(serialize_message(Empty()), Empty) == bytes.fromhex("0001000000000000")
    with pytest.raises(KeyError):
        reader(hm.GoalDistance, ["no_such_field"])
    # A stranger's command whose name is not UTF-8, or holds a NUL: read as rclpy reads it
    # (bad bytes replaced, up to the NUL), never an exception in the simulator's callback.
    fields = ["header.stamp.sec", "header.stamp.nanosec", "omega_rad_s", "controller"]
    good = packer(hm.RotorCommand, field_names(hm.RotorCommand))(1, 2, "motor", 30.0, "ab\x00c")
    bad = good.replace(b"ab\x00c\x00", b"a\xff\xfec\x00")
    for data in (good, bad):
        back = deserialize_message(data, hm.RotorCommand)
        want = (1, 2, 30.0, back.controller)
        assert reader(hm.RotorCommand, fields)(data) == want
    assert deserialize_message(good, hm.RotorCommand).controller == "ab"
