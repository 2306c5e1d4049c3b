"""Parameter overrides of a trial's nodes (no rclpy): ``hopper-demo --params`` files, in
either of two forms, ``-p`` values, and the stream profiles.

A file is either the role form, ``{role: {name: value}}`` (``sim``, ``asm``, ...), or the
form ROS 2 writes and ``ros2 launch`` / ``--params-file`` read: node names, each with its
``ros__parameters`` (the files a run writes into its ``params/``), and the wildcards
``/**`` and ``/*`` (every node of the graph). Several files merge in order, as ROS merges
its ``--params-file`` arguments: a later value for the same node and name wins, a
wildcard's value reaching each node that has that parameter.
"""

from __future__ import annotations

import enum
import re
from pathlib import Path

import yaml

from hopper_sim.common.contract import ROLES as NODE_ROLES
from hopper_sim.common.param_spec import ParameterError, role_file

ROLES = tuple(NODE_ROLES)  # the roles a file may name: every node's (contract.ROLES)
ROS_PARAMETERS = "ros__parameters"
# What the graph sets on every node itself: the simulator is the clock, the others follow.
GRAPH_OWN = ("use_sim_time",)


class Streams(enum.Enum):
    """What the simulator publishes: the whole contract, or what the analysis needs."""

    FULL = "full"
    LEAN = "lean"  # config/streams_lean.yaml

    def __str__(self) -> str:
        return self.value


LEAN_STREAMS = Path(__file__).resolve().parents[1] / "config" / "streams_lean.yaml"


def read_overrides(path: Path, o: dict[str, dict], option: str = "--params") -> None:
    """Merge a ``--params`` file (the role form or ROS 2's) into ``o``; ``option`` names
    the file's origin in the error (ParameterError, one line)."""
    extra = _load(path, option)
    where = f"{option} {path}"
    if not isinstance(extra, dict):
        raise ParameterError(f"{where}: must be a mapping of roles or of node names")
    if any(isinstance(v, dict) and ROS_PARAMETERS in v for v in extra.values()):
        _merge_ros_form(extra, o, where)
        return
    for role, values in extra.items():
        if role not in o or not isinstance(values, dict):
            raise ParameterError(
                f"{where}: top-level keys must be roles ({', '.join(o)}) or node names "
                f"with {ROS_PARAMETERS} ({', '.join(node_names())}, /**)"
            )
        o[role].update(values)


def _load(path: Path, option: str):
    try:
        return yaml.safe_load(Path(path).read_text()) or {}
    except OSError as e:
        raise ParameterError(f"{option} {path}: {e.strerror}") from None
    except UnicodeDecodeError:
        raise ParameterError(f"{option} {path}: not a text file") from None
    except yaml.YAMLError as e:
        mark = getattr(e, "problem_mark", None)
        at = f" (line {mark.line + 1})" if mark else ""
        raise ParameterError(f"{option} {path}: not valid YAML{at}") from None


def node_names() -> list[str]:
    """The ROS node name of every role (``contract.ROLES``)."""
    return [NODE_ROLES[r].node_name for r in ROLES]


def _merge_ros_form(extra: dict, o: dict[str, dict], where: str) -> None:
    """ROS 2's form: each key a node name or a wildcard, in the file's order."""
    mixed = [k for k in extra if k in ROLES]
    if mixed:
        raise ParameterError(
            f"{where}: mixes roles ({mixed[0]}) with node names and {ROS_PARAMETERS}: "
            "one form a file"
        )
    for key, entry in extra.items():
        if not (isinstance(key, str) and isinstance(entry, dict)):
            raise ParameterError(f"{where}: {key!r}: must be a node name with {ROS_PARAMETERS}")
        values = entry.get(ROS_PARAMETERS)
        if set(entry) != {ROS_PARAMETERS} or not isinstance(values, dict):
            raise ParameterError(
                f"{where}: {key}: must hold only a mapping '{ROS_PARAMETERS}' (namespaces as "
                "nested keys are not taken: write /namespace/node)"
            )
        roles = matching_roles(key)
        if not roles:
            raise ParameterError(
                f"{where}: {key}: names no node of the graph ({', '.join(node_names())})"
            )
        for name, value in values.items():
            apply_value(o, roles, str(name), value, f"{where}: {key}")


def matching_roles(pattern: str) -> list[str]:
    """The roles whose node a ROS 2 parameter file's key names: ``hopper_sim`` or
    ``/hopper_sim``, or a wildcard (``**`` any namespaces, ``*`` any part of a name)."""
    full = pattern if pattern.startswith("/") else "/" + pattern
    parts = re.split(r"(/\*\*/|\*\*|\*)", full)
    wild = {"/**/": "(/.*)?/", "**": ".*", "*": "[^/]*"}  # /**/x: x in any namespace, root too
    regex = "".join(wild.get(p, re.escape(p)) for p in parts)
    return [r for r in ROLES if re.fullmatch(regex, "/" + NODE_ROLES[r].node_name)]


def apply_value(o: dict[str, dict], roles: list[str], name: str, value, where: str) -> None:
    """``name = value`` into each of ``roles`` that has that parameter; a wildcard's
    name no node has, or a named node's unknown name, is refused (ParameterError)."""
    if name in GRAPH_OWN:
        raise ParameterError(f"{where}: {name} is set by the graph (the simulator is the clock)")
    having = [r for r in roles if name in known_names(r)]
    if not having:
        known = sorted({n for r in roles for n in known_names(r)})
        raise ParameterError(f"{where}: unknown parameter '{name}' (known: {', '.join(known)})")
    for role in having:
        o[role][name] = value


def known_names(role: str) -> set[str]:
    """The parameters of ``role``'s node: its file's and those it takes from the
    simulator's (``NodeRole.from_sim``)."""
    return set(role_file(role)) | {name for name, _ in NODE_ROLES[role].from_sim}


def parse_set(text: str) -> tuple[list[str], str, object]:
    """One value set on the command line: hopper's ``ROLE.NAME=VALUE`` (``-p``) or ROS's
    ``[NODE:]NAME:=VALUE`` (``--ros-args -p``), the value read as YAML as ROS reads it:
    (the roles, the name, the value); ParameterError for anything else."""
    if ":=" in text:
        target, _, raw = text.partition(":=")
        node, _, name = target.rpartition(":")
        roles = matching_roles(node) if node else list(ROLES)
        if node and not roles:
            raise ParameterError(f"-p {text}: {node} names no node ({', '.join(node_names())})")
    else:
        target, eq, raw = text.partition("=")
        role, dot, name = target.partition(".")
        if not (eq and dot and role in ROLES):
            raise ParameterError(
                f"-p {text}: must be ROLE.NAME=VALUE (roles: {', '.join(ROLES)}) or, after "
                "--ros-args, [NODE:]NAME:=VALUE"
            )
        roles = [role]
    try:
        value = yaml.safe_load(raw) if raw.strip() else ""
    except yaml.YAMLError:
        raise ParameterError(f"-p {text}: the value is not valid YAML") from None
    return roles, name, value


def set_values(o: dict[str, dict], items: list[str]) -> None:
    """Each ``-p`` item (``parse_set``) into ``o``, in order (ParameterError)."""
    for text in items:
        roles, name, value = parse_set(text)
        apply_value(o, roles, name, value, f"-p {text}")


def lean_overrides() -> dict[str, dict]:
    """The ``--streams lean`` overrides (config/streams_lean.yaml)."""
    o: dict[str, dict] = {role: {} for role in ROLES}
    read_overrides(LEAN_STREAMS, o, "--streams lean")
    return o
