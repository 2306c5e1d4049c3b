"""Calibrate the assumed body parameters against the paper's behavioural bands (Sec. 3.2).

Samples candidate bodies from the ranges in ``config/calibration.yaml`` (scrambled Sobol
sequence from scipy, so a run is reproducible from its seed), runs each at the probe
frequencies of every band on the physics core (constant omega, 10 s, the same
statistics as the characterization) and scores how far it is from what the paper
reports. Writes ``DIR/candidates.csv`` (every candidate, its score and the per-band
figures) and ``DIR/best.yaml`` (the overrides of the best one).

    python -m hopper_sim.calibrate --samples 32 --out results/calibration
"""

from __future__ import annotations

import argparse
import csv
import math
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import yaml
from scipy.stats import qmc
from tqdm import tqdm

from hopper_sim.characterize import run_constant
from hopper_sim.param_spec import ParameterError
from hopper_sim.robot_params import RobotParams, load_robot_params

CONFIG = Path(__file__).parent / "config" / "calibration.yaml"
TURN_WINDOW_S = (5.0, 10.0)


@dataclass(frozen=True)
class Probe:
    """What one constant-omega run showed (speed m/s, heading change rad/s, tip amps m)."""

    omega_rad_s: float
    unstable: bool
    speed_m_s: float = math.nan
    turn_rad_s: float = math.nan
    sigma_theta_rad: float = math.nan
    amp_xy_m: float = math.nan
    amp_z_m: float = math.nan


def load_config(path: Path | None = None) -> dict:
    with open(path or CONFIG) as f:
        return yaml.safe_load(f)


def probe(params: RobotParams, omega: float, duration_s: float) -> Probe:
    try:
        row = run_constant(params, omega, duration_s)
    except RuntimeError:  # unstable while settling under gravity: the body cannot stand
        return Probe(omega, True)
    if row["unstable"]:
        return Probe(omega, True)
    t, h = row["times_s"], row["heading_rad"]
    i0, i1 = (int(np.argmin(np.abs(t - x))) for x in TURN_WINDOW_S)
    return Probe(
        omega,
        False,
        speed_m_s=row["D_m_m"],  # Eq. 11 over 1 s intervals: m per s
        turn_rad_s=abs(h[i1] - h[i0]) / (t[i1] - t[i0]),
        sigma_theta_rad=row["sigma_theta_rad"],
        amp_xy_m=max(row["amp_x_m"], row["amp_y_m"]),
        amp_z_m=row["amp_z_m"],
    )


def _mean(probes: list[Probe], attr: str) -> float:
    vals = [getattr(p, attr) for p in probes if not p.unstable]
    return float(np.mean(vals)) if vals else math.nan


def score(bands: dict[str, list[Probe]], tg: dict) -> dict[str, float]:
    """Penalties >= 0 per criterion (0 = the paper's words hold); 'total' is their sum.
    A body that falls over in a band where the paper's robot walks gets a large penalty."""
    pen: dict[str, float] = {}
    walking = [p for b in ("still", "low", "high") for p in bands[b]]
    pen["falls_below_50"] = 5.0 * sum(p.unstable for p in walking)
    still_v = _mean(bands["still"], "speed_m_s")
    low_v = _mean(bands["low"], "speed_m_s")
    high_v = _mean(bands["high"], "speed_m_s")
    lo, hi = tg["low_speed_m_s"]

    def miss(x):  # NaN (no stable run) counts as a full miss
        return 1.0 if math.isnan(x) else x

    pen["still_moves"] = miss(max(0.0, still_v / tg["still_max_speed_m_s"] - 1.0))
    pen["low_speed"] = miss(abs(math.log(min(max(low_v, lo), hi) / low_v)) if low_v > 0 else 1.0)
    # "Changes direction": the paper's own measure is a scattered direction of travel
    # (sigma_theta, Fig. 6b); reaching a goal also needs the heading to turn, so both count.
    turn = _mean(bands["low"], "turn_rad_s")
    sth = _mean(bands["low"], "sigma_theta_rad")
    pen["low_no_scatter"] = miss(max(0.0, 1.0 - sth / tg["low_min_sigma_theta_rad"]))
    pen["low_no_turn"] = miss(max(0.0, 1.0 - turn / tg["low_min_turn_rad_s"]))
    pen["high_not_faster"] = miss(max(0.0, 1.0 - high_v / (tg["high_speed_ratio"] * low_v)))
    pen["high_turns"] = miss(
        max(0.0, _mean(bands["high"], "turn_rad_s") / tg["high_max_turn_rad_s"] - 1.0)
        + max(0.0, _mean(bands["high"], "sigma_theta_rad") / tg["high_max_sigma_theta_rad"] - 1.0)
    )
    low_ok = [p.amp_z_m >= p.amp_xy_m for p in bands["low"] if not p.unstable]
    high_ok = [p.amp_xy_m > p.amp_z_m for p in bands["high"] if not p.unstable]
    pen["tip_axes"] = (1.0 - np.mean(low_ok) if low_ok else 1.0) + (
        1.0 - np.mean(high_ok) if high_ok else 1.0
    )
    pen["stable_above_50"] = 1.0 - float(np.mean([p.unstable for p in bands["unstable"]]))
    pen["total"] = float(sum(pen.values()))
    return pen


def candidates(space: dict[str, list[float]], n: int, seed: int) -> list[dict[str, float]]:
    names = list(space)
    unit = qmc.Sobol(len(names), scramble=True, seed=seed).random(n)
    lo = np.array([space[k][0] for k in names])
    hi = np.array([space[k][1] for k in names])
    return [dict(zip(names, map(float, lo + u * (hi - lo)), strict=True)) for u in unit]


def evaluate(base: RobotParams, cands: list[dict], cfg: dict, jobs: int) -> list[dict]:
    bands = cfg["bands"]
    work = [
        (i, b, w)
        for i, c in enumerate(cands)
        for b, ws in bands.items()
        for w in ws
        if _valid(base, c)
    ]
    results: dict[int, dict[str, list[Probe]]] = {}
    with ProcessPoolExecutor(jobs) as ex:
        futs = {
            ex.submit(probe, base.replace(**cands[i]), w, cfg["duration_s"]): (i, b)
            for i, b, w in work
        }
        for fut in tqdm(futs, desc="calibration runs", unit="run"):
            i, b = futs[fut]
            results.setdefault(i, {k: [] for k in bands})[b].append(fut.result())
    rows = []
    for i, c in enumerate(cands):
        if i not in results:
            rows.append({**c, "total": math.inf, "note": "invalid body (see robot_params)"})
            continue
        pen = score(results[i], cfg["targets"])
        figs = {
            f"{b}_{attr}": _mean(ps, attr)
            for b, ps in results[i].items()
            for attr in ("speed_m_s", "turn_rad_s", "sigma_theta_rad")
        }
        rows.append({**c, **pen, **figs, "note": ""})
    return rows


def _valid(base: RobotParams, overrides: dict) -> bool:
    try:
        base.replace(**overrides)
    except ParameterError:
        return False
    return True


def write_rows(rows: list[dict], path: Path) -> None:
    keys = list(dict.fromkeys(k for r in rows for k in r))
    with open(path, "w", newline="") as f:
        w = csv.DictWriter(f, keys)
        w.writeheader()
        for r in sorted(rows, key=lambda r: r["total"]):
            w.writerow({k: (f"{v:.6g}" if isinstance(v, float) else v) for k, v in r.items()})


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("--config", type=Path, default=None, help="calibration YAML")
    ap.add_argument("--model", default=None, help="base robot YAML (default config/robot.yaml)")
    ap.add_argument("--samples", type=int, default=32, help="candidates (a power of 2)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--include-base", action="store_true", help="also score the base model")
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--out", type=Path, required=True)
    args = ap.parse_args(argv)
    cfg = load_config(args.config)
    base = load_robot_params(args.model)
    cands = candidates(cfg["search"], args.samples, args.seed)
    if args.include_base:
        cands.insert(0, {k: getattr(base, k) for k in cfg["search"]})
    rows = evaluate(base, cands, cfg, args.jobs)
    args.out.mkdir(parents=True, exist_ok=True)
    write_rows(rows, args.out / "candidates.csv")
    best = min(rows, key=lambda r: r["total"])
    with open(args.out / "best.yaml", "w") as f:
        yaml.safe_dump({k: best[k] for k in cfg["search"]}, f, sort_keys=False)
    print(
        f"best score {best['total']:.3f}: " + ", ".join(f"{k}={best[k]:.4g}" for k in cfg["search"])
    )
    print(f"wrote {args.out / 'candidates.csv'} and {args.out / 'best.yaml'}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
