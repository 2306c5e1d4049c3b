"""hopper_interfaces_msgs: installed definitions, and every custom type crossing
process boundaries over Fast DDS with every field intact."""

from __future__ import annotations

import random
import sys
from pathlib import Path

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
