"""hopper_interfaces_msgs: installed definitions, and every custom type crossing
process boundaries over Fast DDS with every field intact."""

from __future__ import annotations

import random
import sys
from pathlib import Path
from types import SimpleNamespace

import pytest
from conftest import REPO, wait_for
from helpers.msg_echo import TYPES
from ros_helpers import LATCHED

import hopper_interfaces_msgs.msg as hm


def fill(msg, rng: random.Random):
    """Set every field of ``msg`` (recursively) to a random non-default value."""
    for name, typ in msg.get_fields_and_field_types().items():
        value = getattr(msg, name)
        if typ.startswith("sequence<double"):
            setattr(msg, name, [rng.uniform(-100, 100) for _ in range(rng.randint(1, 5))])
        elif typ == "double":
            setattr(msg, name, rng.uniform(-1e3, 1e3))
        elif typ in ("uint8",):
            setattr(msg, name, rng.randint(1, 5))
        elif typ in ("uint32",):
            setattr(msg, name, rng.randint(1, 2**32 - 1))
        elif typ in ("int32",):
            setattr(msg, name, rng.randint(-(2**31), 2**31 - 1))
        elif typ == "boolean":
            setattr(msg, name, True)
        elif typ == "string":
            setattr(msg, name, f"text-{rng.randint(0, 10**6)}")
        elif hasattr(value, "get_fields_and_field_types"):
            fill(value, rng)
        else:
            raise AssertionError(f"unhandled field type {typ} in {type(msg).__name__}.{name}")
    return msg


def test_definitions_installed_in_venv_share():
    share = Path(sys.prefix) / "share" / "hopper_interfaces_msgs" / "msg"
    for name in TYPES:
        text = (share / f"{name}.msg").read_text()
        assert text == (REPO / "hopper_interfaces_msgs" / "msg" / f"{name}.msg").read_text()
        assert "std_msgs/Header header" in text


def test_every_field_documented_with_unit_or_meaning():
    for name in TYPES:
        for line in (
            (REPO / "hopper_interfaces_msgs" / "msg" / f"{name}.msg").read_text().splitlines()
        ):
            code = line.split("#")[0].strip()
            if code and "=" not in code:
                assert "#" in line, f"{name}: field without a comment: {line!r}"


def test_every_custom_type_round_trips_between_processes(graph, ros):
    """Test process -> echo process -> test process; transient-local QoS on both legs so
    nothing depends on who matched first."""
    graph.start("echo", [sys.executable, str(REPO / "tests" / "helpers" / "msg_echo.py")])
    rng = random.Random(7)
    sent, got, pubs = {}, {}, {}
    for name in TYPES:
        cls = getattr(hm, name)
        got[name] = ros.collect(cls, f"/echo_out/{name}", LATCHED)
        pubs[name] = ros.publisher(cls, f"/echo_in/{name}", LATCHED)
        sent[name] = [fill(cls(), rng) for _ in range(3)]
        for m in sent[name]:
            pubs[name].publish(m)
    wait_for(lambda: all(len(got[n]) >= 3 for n in TYPES), 30, "all echoed messages")
    for name in TYPES:
        assert got[name] == sent[name], name
        assert got[name][0] != getattr(hm, name)(), f"{name} arrived with default fields"


def _stamp(ns: int):
    m = hm.TipState().header.stamp
    m.sec, m.nanosec = divmod(ns, 10**9)
    return m


def _same(encoder, ours: bytes, msg) -> None:
    """``ours`` is rclpy's serialization of ``msg`` but for the padding (zeros here)."""
    from rclpy.serialization import deserialize_message, serialize_message

    theirs = bytearray(serialize_message(msg))
    assert len(ours) == len(theirs)
    assert all(ours[i] == 0 for i in encoder.padding)
    for i in encoder.padding:
        theirs[i] = 0
    assert ours == bytes(theirs)
    assert deserialize_message(ours, type(msg)) == msg


def test_packed_stream_messages_are_what_rclpy_serializes():
    """The reading's pose and rotor state and the tip state, packed from their values
    (``cdr.packer``, as the simulator publishes them), for random values, frames of every
    length and large stamps: rclpy's own serialization made canonical (its length and
    bytes, padding zeroed), and rclpy reads every field back."""
    from geometry_msgs.msg import PoseStamped
    from rclpy.serialization import deserialize_message, serialize_message

    from hopper_sim.wire.cdr import HEADER_FIELDS, field_names, packer
    from hopper_sim.wire.cdr_canonical import canonical

    def check(msg, values) -> None:
        cls = type(msg)
        ours = packer(cls, field_names(cls))(*divmod(ns, 10**9), frame, *values)
        assert ours == canonical(serialize_message(msg), cls)
        assert deserialize_message(ours, cls) == msg

    assert field_names(hm.TipState)[:3] == list(HEADER_FIELDS)
    rng = random.Random(11)
    for _ in range(40):
        ns = rng.randint(0, 2**31 * 10**9 - 1)
        vals = [rng.uniform(-1e3, 1e3) for _ in range(9)]
        frame = "w" * rng.randint(0, 9)
        pose = PoseStamped()
        pose.header.stamp, pose.header.frame_id = _stamp(ns), frame
        q = pose.pose.position, pose.pose.orientation
        q[0].x, q[0].y, q[0].z, q[1].x, q[1].y, q[1].z, q[1].w = vals[:7]
        check(pose, vals[:7])
        rotor = hm.RotorState(omega_rad_s=vals[0], angle_rad=vals[1], commanded_omega_rad_s=vals[2])
        rotor.header.stamp, rotor.header.frame_id = _stamp(ns), frame
        check(rotor, vals[:3])
        tip = hm.TipState()
        tip.header.stamp, tip.header.frame_id = _stamp(ns), frame
        p, v, a = tip.position, tip.velocity, tip.acceleration
        p.x, p.y, p.z, v.x, v.y, v.z, a.x, a.y, a.z = vals
        check(tip, vals)


def test_cdr_templates_are_what_rclpy_serializes():
    """The simulator's stream topics are published as CDR bytes built by wire.cdr:
    for random values, names of every length (each string's padding differs) and large
    stamps, they have rclpy's own serialization's length and bytes everywhere but the
    alignment padding (zeros here, left unset by rclpy), and rclpy reads every field back."""
    from geometry_msgs.msg import TransformStamped
    from sensor_msgs.msg import JointState
    from tf2_msgs.msg import TFMessage

    from hopper_sim.wire.cdr_templates import JointStateCdr, TFMessageCdr

    rng = random.Random(7)
    stamp, same = _stamp, _same

    for trial in range(40):
        ns = rng.randint(0, 2**31 * 10**9 - 1)
        frame = "w" * rng.randint(0, 9)
        names = [f"J{'x' * rng.randint(0, 7)}{i}" for i in range(rng.randint(1, 10))]
        q, qd, tau = ([rng.uniform(-5, 5) for _ in names] for _ in range(3))
        js = JointState(name=names, position=q, velocity=qd, effort=tau)
        js.header.stamp, js.header.frame_id = stamp(ns), frame
        enc = JointStateCdr(names, frame)
        same(enc, enc.encode(ns, q, qd, tau), js)

        pairs = [("p" * rng.randint(1, 6), "c" * rng.randint(1, 6)) for _ in range(trial % 12)]
        poses = [
            (
                tuple(rng.uniform(-2, 2) for _ in range(3)),
                tuple(rng.uniform(-1, 1) for _ in range(4)),
            )
            for _ in pairs
        ]
        tf = TFMessage()
        for (parent, child), (xyz, quat) in zip(pairs, poses, strict=True):
            t = TransformStamped()
            t.header.stamp, t.header.frame_id, t.child_frame_id = stamp(ns), parent, child
            tr, rot = t.transform.translation, t.transform.rotation
            tr.x, tr.y, tr.z = xyz
            rot.x, rot.y, rot.z, rot.w = quat
            tf.transforms.append(t)
        if not pairs:
            with pytest.raises(ValueError):
                TFMessageCdr(pairs)
            continue
        enc = TFMessageCdr(pairs)
        same(enc, enc.encode(ns, [SimpleNamespace(xyz=x, quat=q) for x, q in poses]), tf)
    with pytest.raises(ValueError):
        JointStateCdr([])
