"""What a calibration run leaves besides its evaluations: every probe run of a scored
start (``probes.csv``), the best candidate as robot.yaml values (``best.yaml``), the
search's course (``search.png``) and the steering trade-off (``tradeoff.png``)."""

from __future__ import annotations

import csv
import math
from pathlib import Path

import numpy as np
import yaml

from hopper_sim.body.robot_params import RobotParams
from hopper_sim.common.cells import write_rows
from hopper_sim.science.calibration.body import body
from hopper_sim.science.calibration.statements import run_list

BEST_KEYS = ("body_mass_kg", "beam_linear_density_kg_per_m", "foot_linear_density_kg_per_m",
             "joint_damping_n_m_s_per_rad", "rotor_offset_y_m", "l_o_direction_rad")  # fmt: skip


def write_probes(probes: list[dict], path: Path) -> None:
    """Every probe run of an evaluation: variant, omega (rad/s) and its figures."""
    rows = [
        {k: float(v) if isinstance(v, np.floating) else v for k, v in p.items()} for p in probes
    ]
    write_rows(path, rows)


def read_evaluations(path: Path) -> list[dict]:
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def write_best(
    rows: list[dict], base: RobotParams, fixed: dict, names: list[str], path: Path
) -> dict:
    """The best row's values as robot.yaml keys (the motor mass as a comment's figure);
    ``names``: the values the run searched."""
    best = min(rows, key=lambda r: float(r["total"]))
    x = {k: float(best[k]) for k in names}
    p = body(base, fixed, x)
    doc = {
        **{k: round(float(getattr(p, k)), 4) for k in BEST_KEYS},
        "search_values": {k: x[k] for k in x},
        "motor_mass_kg (derived)": round(p.motor_mass_kg, 4),
        "score": float(best["total"]),
        "reading": best["reading"],
        "seed": int(best["seed"]),
        "generation": int(best["generation"]),
        "candidate": int(best["candidate"]),
    }
    with open(path, "w") as f:
        yaml.safe_dump(doc, f, sort_keys=False)
    return doc


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def plot_search(rows: list[dict], names: list[str], path: Path) -> None:
    """Score per evaluation (and best so far), and each searched value per evaluation."""
    plt = _pyplot()
    total = np.array([float(r["total"]) for r in rows])
    fig, axes = plt.subplots(len(names) + 1, 1, figsize=(7, 1.6 * (len(names) + 1)), sharex=True)
    axes[0].plot(total, ".", ms=3, label="candidate")
    axes[0].plot(np.minimum.accumulate(total), "-", label="best so far")
    axes[0].set_ylabel("penalty")
    axes[0].set_yscale("symlog", linthresh=0.1)
    axes[0].legend(fontsize=7)
    best = int(np.argmin(total))
    for ax, k in zip(axes[1:], names, strict=True):
        v = np.array([float(r[k]) for r in rows])
        ax.plot(v, ".", ms=3)
        ax.axhline(v[best], color="C1", lw=0.8)
        ax.set_ylabel(k.replace("_", " "), fontsize=6)
    axes[-1].set_xlabel("evaluation")
    fig.suptitle(f"CMA-ES calibration ({rows[0]['reading']}, seed {rows[0]['seed']})", fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def plot_tradeoff(rows: list[dict], cfg: dict, path: Path) -> None:
    """The steering trade-off of every candidate: the slow gait's long-run heading rate
    (deg/s) against the fast gait's turn radius (m, its speed over its heading rate),
    coloured by the slow gait's speed; the targets as lines, the best candidate ringed."""
    plt = _pyplot()

    def col(name):
        return np.array([float(r[name]) if r.get(name) not in (None, "") else np.nan for r in rows])

    slow_turn, slow_v = col("slow_turn_deg_s"), col("slow_speed_mm_s")
    radius = 1e-3 * col("fast_speed_mm_s") / np.radians(np.maximum(col("fast_turn_deg_s"), 1e-6))
    tg = cfg["targets"]
    fig, ax = plt.subplots(figsize=(6.4, 4.4))
    sc = ax.scatter(slow_turn, radius, c=np.log10(np.maximum(slow_v, 1e-3)), s=12, cmap="viridis")
    fig.colorbar(sc, ax=ax, label="log10 slow speed (mm/s)")
    best = int(np.nanargmin(col("total")))
    ax.scatter(slow_turn[best], radius[best], s=90, facecolors="none", edgecolors="C3")
    ax.axvline(math.degrees(tg["slow_min_turn_rad_s"]), color="C3", lw=0.8, ls="--")
    ax.axhline(tg["fast_min_turn_radius_m"], color="C3", lw=0.8, ls="--")
    ax.set_yscale("log")
    ax.set_xlabel("slow attractor: long-run heading rate (deg/s, nominal body)")
    ax.set_ylabel("fast attractor: turn radius (m)")
    ax.set_title("wanted: right of and above the dashed lines", fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def report(cal, bodies: int, minutes: float, jobs: int, log=print) -> None:
    """A finished run's throughput (``bodies`` evaluated in ``minutes`` min on ``jobs``
    workers), its best.yaml, search.png and tradeoff.png, and the lines that say so
    (``cal``: the ``run.Calibration``)."""
    runs = bodies * len(run_list(cal.cfg))
    log(
        f"throughput: {bodies} bodies ({runs} runs) in {minutes:.1f} min on {jobs} "
        f"workers: {bodies / minutes:.1f} body evaluations per minute"
    )
    rows = read_evaluations(cal.csv_path)
    best = write_best(rows, cal.base, cal.fixed, cal.space.names, cal.out / "best.yaml")
    plot_search(rows, cal.space.names, cal.out / "search.png")
    plot_tradeoff(rows, cal.cfg, cal.out / "tradeoff.png")
    values = ", ".join(f"{k}={v}" for k, v in best.items() if k.endswith(("_per_m", "_rad", "_m")))
    log(f"best penalty {best['score']:.3f}: motor {best['motor_mass_kg (derived)']} kg, {values}")
    log(f"wrote {cal.csv_path}, best.yaml, search.png and tradeoff.png in {cal.out}")
