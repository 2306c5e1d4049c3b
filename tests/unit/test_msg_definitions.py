"""The bags' ``ros2msg`` schemas (``recording.msg_definitions``) against rosbags' own
parser and generator: the same types and fields, but the installed files' text; a bag of
an older schema (GoalDistance before its bearing) still reads."""

from __future__ import annotations

import math

import pytest
from rosbags.typesys import Stores, get_types_from_msg, get_typestore

from hopper_sim.common.contract import TOPIC_TYPES
from hopper_sim.recording.msg_definitions import SEPARATOR, full_definition, msg_text, split_type

GRAPH_TYPES = sorted(set(TOPIC_TYPES.values()))


def parts(type_name: str, text: str) -> list[tuple[str, str]]:
    """A full schema as (pkg/msg/Type, its text), the root first, as bag readers split it."""
    first, *rest = text.split(SEPARATOR + "\n")
    out = [(type_name, first)]
    for part in rest:
        head, body = part.split("\n", 1)
        pkg, name = split_type(head.removeprefix("MSG: "))
        out.append((f"{pkg}/msg/{name}", body))
    return out


def parse(type_name: str, text: str) -> dict:
    """Every type a full schema defines, in its order, by rosbags' .msg parser."""
    types: dict = {}
    for name, body in parts(type_name, text):
        types.update(get_types_from_msg(body, name))
    return types


@pytest.mark.parametrize("type_name", GRAPH_TYPES)
def test_each_schema_defines_what_rosbags_generates(type_name):
    """Our dependency walk finds the types rosbags' parser finds, in the same order, and
    each standard type has the fields of rosbags' Jazzy store."""
    store = get_typestore(Stores.ROS2_JAZZY)
    ours = parse(type_name, full_definition(type_name))
    for name, fields in ours.items():
        if name in store.fielddefs:
            assert fields == store.fielddefs[name], name
    store.register({k: v for k, v in ours.items() if k not in store.fielddefs})
    generated, _ = store.generate_msgdef(type_name, ros_version=2)
    assert list(parse(type_name, generated).items()) == list(ours.items())


@pytest.mark.parametrize("type_name", GRAPH_TYPES)
def test_each_schema_is_the_installed_files_verbatim_where_rosbags_is_not(type_name):
    """Why msg_definitions is kept beside rosbags: rosbag2 writes each .msg file as it is
    (comments with units and meanings, constants as written); rosbags' generator gives
    the parsed fields again, without them."""
    text = full_definition(type_name)
    for name, body in parts(type_name, text):
        assert body.rstrip("\n") == msg_text(*split_type(name)).rstrip("\n"), name
    store = get_typestore(Stores.ROS2_JAZZY)
    store.register({k: v for k, v in parse(type_name, text).items() if k not in store.fielddefs})
    generated, _ = store.generate_msgdef(type_name, ros_version=2)
    assert "#" in text
    assert "#" not in generated, "rosbags now keeps the files' text: it could write the schemas"


# ---------------------------------------------------------------- bags of older schemas
# GoalDistance.msg as bags recorded before the bearing carry it (their schema's root part)
GOAL_DISTANCE_BEFORE_BEARING = """\
# The robot's only sensor (paper Eq. 14): distance d(t) from the point connecting
# the beam and the foot to the goal. Published once per control period.

std_msgs/Header header        # stamp: sim time t_k of control step k; frame_id: "world"
float64 distance_m            # m, Euclidean distance in the x-y plane
geometry_msgs/Point goal      # m, world frame; z is 0
"""
GOAL_TYPE = "hopper_interfaces_msgs/msg/GoalDistance"


def old_goal_schema() -> str:
    """The full schema an old bag holds: the old root, the same dependencies."""
    _root, deps = full_definition(GOAL_TYPE).split(SEPARATOR + "\n", 1)
    return f"{GOAL_DISTANCE_BEFORE_BEARING}{SEPARATOR}\n{deps}"


def goal_bag(path, definition: str | None, payloads: list[bytes]):
    from hopper_sim.common import contract
    from hopper_sim.recording.bag_writer import BagWriter, TopicInfo

    w = BagWriter(path)
    w.add_topic(TopicInfo(contract.GOAL_DISTANCE, GOAL_TYPE, [], "", definition))
    for k, data in enumerate(payloads):
        w.write(contract.GOAL_DISTANCE, data, k * 50_000_000)
    w.close()
    return path


def old_readings(n: int) -> list[bytes]:
    """GoalDistance payloads of the old schema, encoded from that schema alone (mcap_ros2's
    encoder, as any ROS 2 writer of the old type would have sent them)."""
    from mcap_ros2._dynamic import serialize_dynamic

    encode = serialize_dynamic(GOAL_TYPE, old_goal_schema())[GOAL_TYPE]
    return [
        encode({"header": {"stamp": {"sec": 0, "nanosec": k * 50_000_000}, "frame_id": "world"},
                "distance_m": 1.4 - k * 1e-3, "goal": {"x": 1.0, "y": 1.0, "z": 0.0}})
        for k in range(n)
    ]  # fmt: skip


def test_a_bag_recorded_before_the_bearing_still_reads(tmp_path):
    """An old bag decodes with the schema it recorded: its distances, no bearing (NaN),
    complete; the recorder's live reader of the fields before the bearing reads its
    payloads too. A new bag's readings carry their bearing."""
    from rclpy.serialization import serialize_message

    from hopper_interfaces_msgs.msg import GoalDistance
    from hopper_sim.analysis.trials import load_trial
    from hopper_sim.recording.recorder_core import READ_GOAL

    old = old_readings(20)
    trial = load_trial(goal_bag(tmp_path / "old", old_goal_schema(), old))
    assert trial.report.complete, trial.report.describe()
    assert trial.d == [1.4 - k * 1e-3 for k in range(20)]
    assert len(trial.bearing) == 20 and all(math.isnan(b) for b in trial.bearing)
    assert trial.goal == (1.0, 1.0)
    assert [READ_GOAL(p) for p in old] == [(0, k * 50_000_000, 1.4 - k * 1e-3) for k in range(20)]

    new = []
    for k in range(20):
        g = GoalDistance(distance_m=1.4 - k * 1e-3, bearing_rad=0.1 * k - 1.0)
        g.header.stamp.nanosec, g.header.frame_id = k * 50_000_000, "world"
        new.append(serialize_message(g))
    assert all(len(n) >= len(o) + 8 for n, o in zip(new, old, strict=True))  # one float64 more
    trial = load_trial(goal_bag(tmp_path / "new", None, new))  # the installed schema
    assert trial.report.complete
    assert trial.bearing == [0.1 * k - 1.0 for k in range(20)]
    assert "bearing_rad" not in old_goal_schema().split(SEPARATOR)[0]
    assert "float64 bearing_rad" in full_definition(GOAL_TYPE).split(SEPARATOR)[0]
