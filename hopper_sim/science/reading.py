"""The setting a ``hopper-demo --params`` file gives the science commands (the body, the
goal, the ASM's values), read and checked before any trial runs, without importing the
physics (a refused file is one line, not a pybullet banner and a line)."""

from __future__ import annotations

import hashlib
from pathlib import Path

import yaml

from hopper_sim.body.robot_params import load_robot_params
from hopper_sim.common.param_spec import ParameterError


def reading(params_file: Path | None) -> tuple[str, dict, tuple[float, float], dict]:
    """``(label, body, goal (m), asm overrides)`` of a ``--params`` file (its ``sim``
    model_file, goal_x_m, goal_y_m and its ``asm`` values; absent: the YAMLs' defaults).
    The label names the reading: 12 hex digits of the body's, goal's and ASM values'
    YAML. Everything is checked here, before any trial runs (ParameterError)."""
    from hopper_asm.asm_params import asm_params
    from hopper_sim.nodes.sim_params import sim_config

    p = (yaml.safe_load(params_file.read_text()) if params_file else None) or {}
    sim, asm = (p.get("sim") or {}, p.get("asm") or {}) if isinstance(p, dict) else (0, 0)
    if not (isinstance(sim, dict) and isinstance(asm, dict)):
        raise ParameterError(f"{params_file}: not a --params file (sim: and asm: mappings)")
    asm_params(**asm)
    cfg = sim_config(**{k: sim[k] for k in ("goal_x_m", "goal_y_m") if k in sim})
    body = load_robot_params(sim.get("model_file"))
    text = yaml.safe_dump({"body": body.to_dict(), "goal": [cfg.goal_x_m, cfg.goal_y_m],
                           "asm": asm}, sort_keys=True)  # fmt: skip
    label = hashlib.sha1(text.encode()).hexdigest()[:12]
    return label, body, (cfg.goal_x_m, cfg.goal_y_m), dict(asm)
