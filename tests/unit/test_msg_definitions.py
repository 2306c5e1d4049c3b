"""The bags' ``ros2msg`` schemas (``recording.msg_definitions``) against rosbags' own
parser and generator: the same types and fields, but the installed files' text."""

from __future__ import annotations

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
