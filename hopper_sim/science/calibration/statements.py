"""Sec. 3.2's behaviour statements as numbers: what a body shows at constant omega (a
probe), what each statement costs where the body misses it (penalties >= 0, 0 where the
paper's words hold), and a candidate's score over its probe runs.

Each probe runs the physics core at constant omega (10 s after the settle, the
characterization's statistics over t = 5..10 s). The ASM's attractors run
``attractor_duration_s`` (default ``duration_s``); from 20 s on, their heading rate is the
long-run one (a line through the heading over t >= 10 s) instead of the 5 s window's. They
are scored under every perturbation of the config and the worst variant counts; their
neighbours and the still band are scored on the nominal body. The probe frequencies of
the attractors are the ASM's (``asm_node.yaml``), the rest ``config/calibration.yaml``'s.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import yaml

from hopper_asm.asm_params import asm_params
from hopper_sim.analysis.motion import heading_rate_fit
from hopper_sim.body.robot_params import RobotParams
from hopper_sim.common.param_spec import ParameterError
from hopper_sim.science.constant_omega import run_constant

CONFIG = Path(__file__).resolve().parents[2] / "config" / "calibration.yaml"
PENALTY_CAP = 3.0  # one criterion can cost at most this much (keeps the landscape smooth)
UNSTABLE_PENALTY = 10.0
LONG_RUN_FROM_S = 10.0  # a long run's heading rate is fitted from here on (s)
CONFIG_SECTIONS = ("search", "start", "readings", "probes", "duration_s", "perturbations",
                   "targets", "optimizer")  # fmt: skip


def attractors_rad_s() -> tuple[float, float]:
    """Eq. 13's attractors (rad/s), slow then fast: the ASM's (``asm_node.yaml``)."""
    slow, fast = asm_params()["attractors_rad_s"]
    return float(slow), float(fast)


def load_config(path: Path | None = None) -> dict:
    """The calibration YAML (ParameterError if it cannot be read or lacks a section), its
    ``probes`` given the attractors as ``slow`` and ``fast`` (rad/s)."""
    path = path or CONFIG
    try:
        cfg = yaml.safe_load(Path(path).read_text())
    except OSError as e:
        raise ParameterError(f"calibration file '{path}' cannot be read: {e.strerror}") from None
    except (yaml.YAMLError, UnicodeDecodeError):
        raise ParameterError(f"calibration file '{path}' is not valid YAML") from None
    missing = [k for k in CONFIG_SECTIONS if not isinstance(cfg, dict) or k not in cfg]
    if missing:
        raise ParameterError(f"calibration file '{path}': no '{missing[0]}' section")
    stated = [k for k in ("slow", "fast") if k in cfg["probes"]]
    if stated:  # one source: a second one could drift from the ASM's
        raise ParameterError(
            f"calibration file '{path}': probes.{stated[0]} is the ASM's attractor "
            "(hopper_asm/config/asm_node.yaml attractors_rad_s), not set here"
        )
    slow, fast = attractors_rad_s()
    cfg["probes"].update(slow=slow, fast=fast)
    return cfg


@dataclass(frozen=True)
class Probe:
    """What one constant-omega run showed: speed (m/s, Eq. 11 per 1 s), heading change
    (rad/s, |net| over 5..10 s), sigma_theta (rad), tip amplitudes (m)."""

    omega_rad_s: float
    unstable: bool
    speed_m_s: float = math.nan
    turn_rad_s: float = math.nan
    sigma_theta_rad: float = math.nan
    amp_xy_m: float = math.nan
    amp_z_m: float = math.nan


def probe(params: RobotParams, omega: float, duration_s: float, rotor_angle: float) -> Probe:
    """One constant-omega run of ``params`` at ``omega`` rad/s for ``duration_s`` s after
    the settle, the rotor started at ``rotor_angle`` rad."""
    try:
        row = run_constant(params, omega, duration_s, rotor_start_angle_rad=rotor_angle)
    except RuntimeError:  # touched the ground while settling: the body cannot stand
        return Probe(omega, True)
    if row["unstable"]:
        return Probe(omega, True)
    turn = row["heading_rate_rad_s"]  # over the 5..10 s window
    if duration_s >= 2 * LONG_RUN_FROM_S:
        turn = heading_rate_fit(row["times_s"], row["heading_rad"], LONG_RUN_FROM_S)
    return Probe(
        omega,
        False,
        speed_m_s=row["D_m_m"],  # Eq. 11 over 1 s intervals: m per s
        turn_rad_s=abs(turn),
        sigma_theta_rad=row["sigma_theta_rad"],
        amp_xy_m=max(row["amp_x_m"], row["amp_y_m"]),
        amp_z_m=row["amp_z_m"],
    )


def _cap(x: float) -> float:
    return PENALTY_CAP if math.isnan(x) else min(PENALTY_CAP, max(0.0, x))


def still_penalty(p: Probe, tg: dict) -> float:
    """The still band: barely moving (``tg``: the config's targets)."""
    if p.unstable:
        return UNSTABLE_PENALTY
    return _cap(p.speed_m_s / tg["still_max_speed_m_s"] - 1.0)


def slow_penalty(p: Probe, tg: dict, turning: bool = True) -> float:
    """Slow attractor: 1-10 mm/s (log distance, decades), scattered, turning, z-heavy tip
    (``tg``: the config's targets; ``turning`` False: the turning target left out)."""
    if p.unstable:
        return UNSTABLE_PENALTY
    lo, hi = tg["slow_speed_m_s"]
    v = max(p.speed_m_s, 1e-7)
    total = _cap(abs(math.log10(min(max(v, lo), hi) / v)))
    total += _cap(1.0 - p.sigma_theta_rad / tg["slow_min_sigma_theta_rad"])
    if turning:
        total += _cap(1.0 - p.turn_rad_s / tg["slow_min_turn_rad_s"])
    return total + _cap(1.0 - p.amp_z_m / p.amp_xy_m)


def fast_penalty(p: Probe, slow_speed_m_s: float, tg: dict, turning: bool = True) -> float:
    """Fast attractor: >= ratio x the slow speed (m/s), straight, an arc of >= the minimum
    turn radius, x/y-heavy tip (``tg``: the config's targets; ``turning`` False: the turn
    radius left out)."""
    if p.unstable:
        return UNSTABLE_PENALTY
    total = _cap(1.0 - p.speed_m_s / (tg["fast_speed_ratio"] * max(slow_speed_m_s, 1e-4)))
    total += _cap(p.sigma_theta_rad / tg["fast_max_sigma_theta_rad"] - 1.0)
    if turning:
        # the path's curvature (turn rate / speed), not the turn rate alone: a slower gait
        # turning as fast walks a tighter arc
        total += _cap(tg["fast_min_turn_radius_m"] * p.turn_rad_s / max(p.speed_m_s, 1e-6) - 1.0)
    return total + _cap(1.0 - p.amp_xy_m / p.amp_z_m)


def score(runs: dict[tuple[str, float], Probe], cfg: dict) -> dict[str, float]:
    """Penalties of one candidate from its probe runs keyed (variant, omega in rad/s)."""
    tg, pr = cfg["targets"], cfg["probes"]
    still_hi, slow, fast = max(pr["still"]), pr["slow"], pr["fast"]
    worst, worst_name = -1.0, ""
    for name in cfg["perturbations"]:
        s = runs[(name, slow)]
        v = still_penalty(runs[(name, still_hi)], tg) + slow_penalty(s, tg)
        v += fast_penalty(runs[(name, fast)], s.speed_m_s, tg)
        if v > worst:
            worst, worst_name = v, name
    nominal_slow = runs[("nominal", slow)].speed_m_s
    around = [still_penalty(runs[("nominal", w)], tg) for w in pr["still"] if w != still_hi]
    around += [slow_penalty(runs[("nominal", w)], tg) for w in pr["slow_neighbours"]]
    around += [fast_penalty(runs[("nominal", w)], nominal_slow, tg) for w in pr["fast_neighbours"]]
    neighbours = 0.5 * float(np.mean(around)) if around else 0.0
    return {
        "total": worst + neighbours,
        "attractors_worst": worst,
        "neighbours": neighbours,
        "worst_variant": worst_name,
    }


def run_list(cfg: dict) -> list[tuple[str, float]]:
    """Every (variant, omega in rad/s) run a candidate needs."""
    pr = cfg["probes"]
    robust = [max(pr["still"]), pr["slow"], pr["fast"]]
    nominal = [*pr["still"], *pr["slow_neighbours"], *pr["fast_neighbours"]]
    runs = [(v, w) for v in cfg["perturbations"] for w in robust]
    return runs + [("nominal", w) for w in nominal if w not in robust]


def run_duration_s(cfg: dict, omega: float) -> float:
    """Sim seconds of a probe run at ``omega`` rad/s: the attractors' long runs, else 10 s."""
    pr = cfg["probes"]
    if omega in (pr["slow"], pr["fast"]):
        return float(cfg.get("attractor_duration_s", cfg["duration_s"]))
    return float(cfg["duration_s"])


def figures(runs: dict[tuple[str, float], Probe], cfg: dict) -> dict[str, float]:
    """The nominal attractor figures and the speed range over the variants, for the CSV."""
    out = {}
    for tag in ("slow", "fast"):
        w = cfg["probes"][tag]
        p = runs[("nominal", w)]
        speeds = [runs[(v, w)].speed_m_s * 1e3 for v in cfg["perturbations"]]
        out.update(
            {
                f"{tag}_speed_mm_s": p.speed_m_s * 1e3,
                f"{tag}_sigma_theta_rad": p.sigma_theta_rad,
                f"{tag}_turn_deg_s": math.degrees(p.turn_rad_s),
                f"{tag}_tip_z_over_xy": p.amp_z_m / p.amp_xy_m,
                f"{tag}_speed_min_mm_s": min(speeds, key=_nan_last),
                f"{tag}_speed_max_mm_s": max(speeds, key=_nan_first),
                f"{tag}_turn_radius_m": p.speed_m_s / max(p.turn_rad_s, 1e-9),
            }
        )
    return out


def _nan_last(x: float) -> float:
    return math.inf if math.isnan(x) else x


def _nan_first(x: float) -> float:
    return -math.inf if math.isnan(x) else x


# the figures of ``nominal_statements`` besides the penalty, in its order
NOMINAL_FIGURES = ("slow_D_m_mm_s", "slow_sigma_theta_rad", "fast_D_m_mm_s",
                   "fast_sigma_theta_rad")  # fmt: skip


def nominal_statements(params: RobotParams, still_rad_s: float, duration_s: float,
                       tg: dict) -> dict:  # fmt: skip
    """Sec. 3.2's statements on one body, without their turning targets: the still, slow
    and fast penalties (``statements``) of three constant-omega runs of ``duration_s`` s
    at ``still_rad_s`` rad/s and at the two attractors (``tg``: the config's targets),
    with the attractors' speeds (mm/s) and sigma_theta (rad)."""
    slow_rad_s, fast_rad_s = attractors_rad_s()
    still, slow, fast = (probe(params, w, duration_s, 0.0)
                         for w in (still_rad_s, slow_rad_s, fast_rad_s))  # fmt: skip
    total = (still_penalty(still, tg) + slow_penalty(slow, tg, turning=False)
             + fast_penalty(fast, slow.speed_m_s, tg, turning=False))  # fmt: skip
    figures = (1e3 * slow.speed_m_s, slow.sigma_theta_rad, 1e3 * fast.speed_m_s,
               fast.sigma_theta_rad)  # fmt: skip
    return {"statements": total, **dict(zip(NOMINAL_FIGURES, figures, strict=True))}
