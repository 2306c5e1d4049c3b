"""Parameter overrides of a trial's nodes, as ``run_demo --params`` files give them
(``{role: {name: value}}``), and the stream profiles (no rclpy)."""

from __future__ import annotations

import enum
from pathlib import Path

import yaml

from hopper_sim.common.contract import ROLES as NODE_ROLES
from hopper_sim.common.param_spec import ParameterError

ROLES = tuple(NODE_ROLES)  # the roles a file may name: every node's (contract.ROLES)


class Streams(enum.Enum):
    """What the simulator publishes: the whole contract, or what the analysis needs."""

    FULL = "full"
    LEAN = "lean"  # config/streams_lean.yaml

    def __str__(self) -> str:
        return self.value


LEAN_STREAMS = Path(__file__).resolve().parents[1] / "config" / "streams_lean.yaml"


def read_overrides(path: Path, o: dict[str, dict], option: str = "--params") -> None:
    """Merge a ``--params``-shaped YAML file (``{role: {name: value}}``) into ``o``;
    ``option`` names the file's origin in the error (ParameterError, one line)."""
    try:
        extra = yaml.safe_load(path.read_text()) or {}
    except OSError as e:
        raise ParameterError(f"{option} {path}: {e.strerror}") from None
    except UnicodeDecodeError:
        raise ParameterError(f"{option} {path}: not a text file") from None
    except yaml.YAMLError as e:
        where = getattr(e, "problem_mark", None)
        at = f" (line {where.line + 1})" if where else ""
        raise ParameterError(f"{option} {path}: not valid YAML{at}") from None
    if not isinstance(extra, dict):
        raise ParameterError(f"{option} {path}: must be a mapping of roles")
    for role, values in extra.items():
        if role not in o or not isinstance(values, dict):
            raise ParameterError(f"{option} {path}: top-level keys must be {', '.join(o)}")
        o[role].update(values)


def lean_overrides() -> dict[str, dict]:
    """The ``--streams lean`` overrides (config/streams_lean.yaml)."""
    o: dict[str, dict] = {role: {} for role in ROLES}
    read_overrides(LEAN_STREAMS, o, "--streams lean")
    return o
