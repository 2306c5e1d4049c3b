"""The Foxglove layout in docs/ names only the graph's topics, and fields they have."""

from __future__ import annotations

import json
import re

from hopper_sim.common import contract
from hopper_sim.common.contract import REPO_ROOT
from hopper_sim.recording.msg_definitions import full_definition

LAYOUT = REPO_ROOT / "docs" / "foxglove_layout.json"
TYPES = {
    contract.ROTOR_STATE: "hopper_interfaces_msgs/msg/RotorState",
    contract.GOAL_DISTANCE: "hopper_interfaces_msgs/msg/GoalDistance",
    contract.POSE: "geometry_msgs/msg/PoseStamped",
}


def _strings(node):
    if isinstance(node, dict):
        for k, v in node.items():
            yield k
            yield from _strings(v)
    elif isinstance(node, list):
        for v in node:
            yield from _strings(v)
    elif isinstance(node, str):
        yield node


def test_every_topic_and_field_path_of_the_layout_exists():
    layout = json.loads(LAYOUT.read_text())
    assert set(layout["configById"]) >= {"3D!hopper", "Plot!omega", "Plot!distance", "Plot!path"}
    paths = {s for s in _strings(layout) if s.startswith("/")}
    assert paths
    for path in paths:
        topic, _, fields = path.partition(".")
        assert topic in contract.GRAPH_TOPICS, path
        if fields:
            text = full_definition(TYPES[topic])
            for name in fields.split("."):
                assert re.search(rf"^\S+\s+{name}\b", text, re.M), path


def test_the_sdk_log_rate_limit_passes_a_burst_then_a_rate_and_counts_the_rest():
    import logging

    from hopper_sim.viewing.foxglove_relay import RateLimit

    now = [0.0]
    limit = RateLimit(burst=3, per_s=2.0, clock=lambda: now[0])
    records = [
        logging.LogRecord("foxglove", logging.ERROR, "", 0, f"m{i}", (), None) for i in range(10)
    ]
    assert [limit.filter(r) for r in records[:5]] == [True, True, True, False, False]
    now[0] = 0.5  # one token back
    assert limit.filter(records[5]) and records[5].getMessage() == "m5 (2 more lines not shown)"
    assert not limit.filter(records[6])
