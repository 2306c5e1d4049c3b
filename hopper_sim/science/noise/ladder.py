"""Fig. 8's ladder on the ASM core alone: which scale of Eq. 12's noise the paper's sigmas
are in (no rclpy, no physics).

Eq. 12 draws eps with standard deviation sigma, but the paper does not say in which unit
its solver drew it; the ASM takes it as ``noise_gain`` (eps ~ N(0, (noise_gain sigma)^2),
asm_node.yaml). The gain is identified here on Fig. 8 alone, from the four statements of
``config/noise_scale.yaml`` (one per panel, fixed before any Fig. 9 run):

============  ====================================================================
panel         statement (N trials of 250 s at d = |(1, 1)| m)
============  ====================================================================
8a, sigma 50  no trial leaves the first well
8b, 100       some trials reach the second well, not all
8c, 150       the median trial switches at least ``alternates_min_switches`` times
8d, 200       the median trial switches at least ``frequent_min_switches`` times,
              and more than at 150
============  ====================================================================

A trial is the ASM's own loop at a fixed distance: omega's path depends on the distance
alone, and Fig. 8's trials start at 1.41 m, where a body that barely moves (8a) stays.
A 250 s trial takes ~75 ms (the integrator in C), so the whole band is minutes.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import yaml

from hopper_asm.asm import Asm
from hopper_asm.asm_params import asm_config
from hopper_sim.common.paper import TRIAL_DURATION_S
from hopper_sim.common.param_spec import ParameterError
from hopper_sim.common.seeds import trial_seed

CONFIG = Path(__file__).resolve().parents[2] / "config" / "noise_scale.yaml"
STATEMENTS = ("still_8a", "starts_8b", "alternates_8c", "frequent_8d")


LADDER_KEYS = ("distance_m", "duration_s", "trials", "still_sigma", "starts_sigma",
               "alternates_sigma", "alternates_min_switches", "frequent_sigma",
               "frequent_min_switches", "map_sigmas", "map_gains", "map_trials",
               "band_gains")  # fmt: skip


def load_config(path: Path | None = None) -> dict:
    """``config/noise_scale.yaml`` (or ``path``) as a dict; ParameterError where it is
    not a mapping with a ``ladder`` mapping of every key of ``LADDER_KEYS``."""
    with open(path or CONFIG) as f:
        cfg = yaml.safe_load(f)
    lad = cfg.get("ladder") if isinstance(cfg, dict) else None
    if not isinstance(lad, dict):
        raise ParameterError(f"{path or CONFIG}: no 'ladder' mapping")
    lad.setdefault("duration_s", TRIAL_DURATION_S)  # the paper's, unless it names one
    missing = [k for k in LADDER_KEYS if k not in lad]
    if missing:
        raise ParameterError(f"{path or CONFIG}: its ladder has no {', '.join(missing)}")
    return cfg


def grid(spec: list[float]) -> list[float]:
    """``[start, stop, step]`` as the values from start to stop inclusive (rounded to
    the step's digits, so that 0.1 steps give 1.5, not 1.5000000000000004)."""
    start, stop, step = (float(v) for v in spec)
    n = int(math.floor((stop - start) / step + 1e-9)) + 1
    digits = max(0, -int(math.floor(math.log10(step))) + 1)
    return [round(start + i * step, digits) for i in range(n)]


@dataclass(frozen=True)
class LadderTrial:
    """One ASM trial at a fixed distance: its basin switches, whether omega reached the
    second well, and the largest omega (rad/s, the ASM's state before the command clip)."""

    sigma: float
    gain: float
    trial: int
    switches: int
    reached_second: bool
    max_omega_rad_s: float


def ladder_trial(
    sigma: float, gain: float, trial: int, distance_m: float, duration_s: float
) -> LadderTrial:
    """The ASM of asm_node.yaml at noise ``sigma`` (the paper's unit) x ``gain``, noise
    seed ``trial_seed(sigma, trial)``, stepped every control period for ``duration_s`` s
    (sim time) on the reading ``distance_m`` (m)."""
    asm = Asm(asm_config(sigma=float(sigma), noise_gain=float(gain)), rng=trial_seed(sigma, trial))
    basin = asm.potential.basin(asm.omega)
    switches, reached, top = 0, basin > 0, asm.omega
    for _ in range(round(duration_s / asm.cfg.dt_s)):
        st = asm.step(distance_m)
        switches += st.basin != basin
        basin = st.basin
        reached |= basin > 0
        top = max(top, st.omega_rad_s)
    return LadderTrial(float(sigma), float(gain), int(trial), switches, reached, float(top))


def trial_row(sigma: float, gain: float, trial: int, distance_m: float, duration_s: float):
    """``ladder_trial`` as a dict (what a worker returns and the store keeps)."""
    return ladder_trial(sigma, gain, trial, distance_m, duration_s).__dict__


def holds(rows: list[dict], cfg: dict) -> dict[str, bool]:
    """Each of Fig. 8's statements on the trials ``rows`` of one gain (all four sigmas of
    the ladder config ``cfg`` among them)."""
    by = {}
    for r in rows:
        by.setdefault(float(r["sigma"]), []).append(r)

    def median(sigma):
        return float(np.median([r["switches"] for r in by[float(sigma)]]))

    reached = [bool(r["reached_second"]) for r in by[float(cfg["starts_sigma"])]]
    return {
        "still_8a": all(r["switches"] == 0 for r in by[float(cfg["still_sigma"])]),
        "starts_8b": any(reached) and not all(reached),
        "alternates_8c": median(cfg["alternates_sigma"]) >= cfg["alternates_min_switches"],
        "frequent_8d": median(cfg["frequent_sigma"]) >= cfg["frequent_min_switches"]
        and median(cfg["frequent_sigma"]) > median(cfg["alternates_sigma"]),
    }


def ladder_sigmas(cfg: dict) -> list[float]:
    """The four sigmas the statements speak of (8a-8d)."""
    return [float(cfg[k]) for k in ("still_sigma", "starts_sigma", "alternates_sigma",
                                    "frequent_sigma")]  # fmt: skip


def band(verdicts: dict[float, dict[str, bool]]) -> list[tuple[float, float]]:
    """The gains where every statement holds, as runs ``(first, last)`` of the grid."""
    runs, start, last = [], None, None
    for g in sorted(verdicts):
        if all(verdicts[g].values()):
            start = g if start is None else start
            last = g
        elif start is not None:
            runs.append((start, last))
            start = None
    if start is not None:
        runs.append((start, last))
    return runs
