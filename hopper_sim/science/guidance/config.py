"""The guidance measurement's YAML (``config/guidance.yaml``), read without the physics."""

from __future__ import annotations

from pathlib import Path

import yaml

from hopper_sim.common.param_spec import ParameterError

CONFIG = Path(__file__).resolve().parents[2] / "config" / "guidance.yaml"
SECTIONS = ("bearings", "sigmas", "duration_s", "near_m", "trials", "statements", "box")


def load_config(path: Path | None = None) -> dict:
    """``config/guidance.yaml`` (or ``path``); ParameterError where a section is missing."""
    with open(path or CONFIG) as f:
        cfg = yaml.safe_load(f)
    missing = [k for k in SECTIONS if not isinstance(cfg, dict) or k not in cfg]
    if missing:
        raise ParameterError(f"{path or CONFIG}: no {', '.join(missing)}")
    return cfg
