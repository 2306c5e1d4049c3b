"""Full ``ros2msg`` schema texts as rosbag2 writes them into MCAP (no rclpy).

The schema of ``pkg/msg/Type`` is its ``.msg`` text followed, for each type it depends
on (depth first, each once), by a line of 80 ``=``, a line ``MSG: pkg/Type`` and that
type's text. The ``.msg`` files come from the installed packages' share directories
(``<prefix>/share/<pkg>/msg/``) of each prefix in AMENT_PREFIX_PATH and of this
interpreter's prefix (the venv is laid out as an ament prefix).

Why not rosbags' generator (``Typestore.generate_msgdef``, rosbags 0.11.9): it writes the
parsed fields again, not the files: no comments, no blank lines, constants as
``uint8 PHASE_RUNNING=0``. For each of the graph's 13 types its text differs from the
file's (std_msgs/String: 12 characters against 263; MarkerArray 2,525 against 9,244), with
the same types and fields (tests/unit/test_msg_definitions.py). rosbag2's own recorder
stores the files as they are, and the Foxglove app shows that text (the units and meanings
are in its comments), so the bags keep it. rosbags also knows only its store's types (the
files of hopper_interfaces_msgs and tf2_msgs would still be read here) and is a test
dependency, not one of the recorder's.
"""

from __future__ import annotations

import os
import re
import sys
from functools import cache
from pathlib import Path

SEPARATOR = "=" * 80
PRIMITIVES = {
    "bool", "byte", "char", "float32", "float64", "int8", "uint8", "int16", "uint16",
    "int32", "uint32", "int64", "uint64", "string", "wstring",
}  # fmt: skip
_FIELD = re.compile(r"^\s*([A-Za-z_][\w/]*)(?:<=\d+)?(?:\[[^\]]*\])?\s+([A-Za-z_]\w*)")


class DefinitionError(LookupError):
    pass


def split_type(type_name: str) -> tuple[str, str]:
    """'pkg/msg/Type' or 'pkg/Type' -> ('pkg', 'Type')."""
    parts = type_name.split("/")
    if len(parts) == 3 and parts[1] == "msg":
        return parts[0], parts[2]
    if len(parts) == 2:
        return parts[0], parts[1]
    raise DefinitionError(f"not a message type name: {type_name!r}")


@cache
def msg_text(pkg: str, name: str) -> str:
    prefixes = [p for p in os.environ.get("AMENT_PREFIX_PATH", "").split(os.pathsep) if p]
    for prefix in [*prefixes, sys.prefix]:
        path = Path(prefix) / "share" / pkg / "msg" / f"{name}.msg"
        if path.is_file():
            return path.read_text()
    raise DefinitionError(f"no definition of {pkg}/msg/{name} under {[*prefixes, sys.prefix]}")


def dependencies(pkg: str, text: str) -> list[tuple[str, str]]:
    """Non-primitive field types of a .msg text, in order, as (pkg, Type)."""
    out = []
    for line in text.splitlines():
        code = line.split("#", 1)[0]
        m = _FIELD.match(code)
        if not m or code[m.end() :].lstrip().startswith("="):  # none, or a constant
            continue
        base = m.group(1)
        if base in PRIMITIVES:
            continue
        if base == "Header":
            dep = ("std_msgs", "Header")
        elif "/" in base:
            dep = split_type(base)
        else:
            dep = (pkg, base)
        out.append(dep)
    return out


@cache
def full_definition(type_name: str) -> str:
    pkg, name = split_type(type_name)
    root = msg_text(pkg, name)
    seen: list[tuple[str, str]] = []

    def visit(p: str, text: str) -> None:
        for dep in dependencies(p, text):
            if dep not in seen:
                seen.append(dep)
                visit(dep[0], msg_text(*dep))

    visit(pkg, root)
    parts = [root.rstrip("\n")]
    for p, n in seen:
        parts.append(f"{SEPARATOR}\nMSG: {p}/{n}\n{msg_text(p, n).rstrip(chr(10))}")
    return "\n".join(parts) + "\n"
