"""The guidance measurement's YAML (``config/guidance.yaml``), read without the physics."""

from __future__ import annotations

from pathlib import Path

import yaml

from hopper_sim.common.paper import NEAR_M, PAPER_SIGMAS, TRIAL_DURATION_S
from hopper_sim.common.param_spec import ParameterError

CONFIG = Path(__file__).resolve().parents[2] / "config" / "guidance.yaml"
SECTIONS = ("bearings", "near_m", "trials", "statements", "box", "search")


def load_config(path: Path | None = None) -> dict:
    """``config/guidance.yaml`` (or ``path``), the paper's sigmas and trial duration where
    it names none, ``near_m`` led by the project's ``NEAR_M``; ParameterError where a
    section is missing."""
    with open(path or CONFIG) as f:
        cfg = yaml.safe_load(f)
    missing = [k for k in SECTIONS if not isinstance(cfg, dict) or k not in cfg]
    if missing:
        raise ParameterError(f"{path or CONFIG}: no {', '.join(missing)}")
    cfg.setdefault("sigmas", list(PAPER_SIGMAS))
    cfg.setdefault("duration_s", TRIAL_DURATION_S)
    cfg["near_m"] = sorted({NEAR_M, *(float(r) for r in cfg["near_m"])})
    return cfg
