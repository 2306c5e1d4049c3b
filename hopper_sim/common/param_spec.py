"""Typed, ranged parameter specifications (no rclpy).

Every node and core validates its parameters through one table of ``Spec`` so that a
bad value stops it at start with one line naming the parameter and what is allowed.
The values themselves live in the YAML files under ``*/config/``.
"""

from __future__ import annotations

import copy
import enum
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml


class ParameterError(ValueError):
    """A parameter is missing, of the wrong type or out of its range."""


@dataclass(frozen=True)
class Spec:
    name: str
    kind: type  # float, int, bool, str, or list (of ``item``)
    lo: float | None = None
    hi: float | None = None
    choices: tuple[str, ...] | None = None
    length: tuple[int, int] | None = None  # allowed list length range, inclusive
    unit: str = ""
    help: str = ""
    item: type = float  # lists: float or str items

    def allowed(self) -> str:
        if self.choices:
            return "one of " + ", ".join(self.choices)
        rng = f"[{_fmt(self.lo, '-inf')}, {_fmt(self.hi, 'inf')}]"
        unit = f" {self.unit}" if self.unit else ""
        if self.kind is list:
            n = self.length or (1, 1000)
            if self.item is str:
                return f"a list of {n[0]}..{n[1]} strings"
            return f"a list of {n[0]}..{n[1]} numbers, each in {rng}{unit}"
        if self.kind is bool:
            return "true or false"
        if self.kind is str:
            return "a string"
        return f"a {'whole number' if self.kind is int else 'finite number'} in {rng}{unit}"

    def check(self, value: Any) -> Any:
        bad = ParameterError(f"parameter '{self.name}' = {value!r}: must be {self.allowed()}")
        if self.kind is bool:
            if not isinstance(value, bool):
                raise bad
            return value
        if self.kind is str:
            if not isinstance(value, str) or (self.choices and value not in self.choices):
                raise bad
            return value
        if self.kind is list:
            if value is None:  # a ROS parameter file gives an empty list as "not set"
                value = []
            if not isinstance(value, (list, tuple)):
                raise bad
            n = self.length or (1, 1000)
            if not n[0] <= len(value) <= n[1]:
                raise bad
            if self.item is str:
                if not all(isinstance(v, str) for v in value):
                    raise bad
                return list(value)
            return [self._number(v, float, bad) for v in value]
        return self._number(value, self.kind, bad)

    def _number(self, v: Any, kind: type, bad: ParameterError):
        if isinstance(v, bool) or not isinstance(v, (int, float)):
            raise bad
        if kind is int and not float(v).is_integer():
            raise bad
        if not math.isfinite(v):
            raise bad
        if (self.lo is not None and v < self.lo) or (self.hi is not None and v > self.hi):
            raise bad
        return int(v) if kind is int else float(v)


def values(kind: type[enum.Enum]) -> tuple[str, ...]:
    """The string values of an enum of options: a ``Spec``'s ``choices`` from the enum
    the code decides on, so that the allowed strings are written once."""
    return tuple(str(k.value) for k in kind)


def _fmt(x: float | None, unbounded: str) -> str:
    return unbounded if x is None else f"{x:g}"


def validate(values: dict[str, Any], specs: list[Spec], where: str = "") -> dict[str, Any]:
    """Check ``values`` against ``specs``: all present, none unknown, each in range."""
    known = {s.name for s in specs}
    prefix = f"{where}: " if where else ""
    unknown = sorted(set(values) - known)
    if unknown:
        raise ParameterError(f"{prefix}unknown parameter '{unknown[0]}' (known: {sorted(known)})")
    out = {}
    for s in specs:
        if s.name not in values:
            raise ParameterError(f"{prefix}parameter '{s.name}' is missing: must be {s.allowed()}")
        try:
            out[s.name] = s.check(values[s.name])
        except ParameterError as e:
            raise ParameterError(prefix + str(e)) from None
    return out


def role_params(role: str, specs: list[Spec], overrides: dict | None = None) -> dict[str, Any]:
    """The validated parameters a node of ``role`` runs with: its parameter file (the one
    source of defaults, ``contract.ROLES``), the values it shares with the simulator from
    the simulator's file (``NodeRole.from_sim``), ``overrides`` merged in."""
    from hopper_sim.common.contract import ROLES

    r = ROLES[role]
    values = load_ros_params_yaml(r.params_file, r.node_name)
    if r.from_sim:
        sim = ROLES["sim"]
        sim_values = load_ros_params_yaml(sim.params_file, sim.node_name)
        values.update({name: sim_values[sim_name] for name, sim_name in r.from_sim})
    values.update(overrides or {})
    return validate(values, specs, r.node_name)


def role_file(role: str) -> dict[str, Any]:
    """The values of ``role``'s parameter file as written there (``contract.ROLES``), not
    validated: for the rooms below the nodes that read one of its facts."""
    from hopper_sim.common.contract import ROLES

    r = ROLES[role]
    return load_ros_params_yaml(r.params_file, r.node_name)


# path -> (its stat's identity, the file's document): a campaign reads the same node
# files again for every job's checks, parameter files and digest (~10 ms a parse)
_PARSED: dict[Path, tuple[tuple[int, int, int], Any]] = {}


def _parsed(path: Path):
    """The YAML document of ``path``, parsed again only when the file changed."""
    st = path.stat()
    stamp = (st.st_ino, st.st_size, st.st_mtime_ns)
    held = _PARSED.get(path)
    if held is None or held[0] != stamp:
        with open(path) as f:
            held = _PARSED[path] = (stamp, yaml.safe_load(f) or {})
    return held[1]


def load_ros_params_yaml(path: str | Path, node_name: str) -> dict[str, Any]:
    """The ``ros__parameters`` of ``node_name`` in a ROS 2 parameter file (or of ``/**``);
    a copy of its own, lists and all."""
    doc = _parsed(Path(path))
    for key in (node_name, "/" + node_name, "/**"):
        if key in doc:
            return copy.deepcopy(dict(doc[key].get("ros__parameters", {})))
    raise ParameterError(f"{path}: no ros__parameters for node '{node_name}'")
