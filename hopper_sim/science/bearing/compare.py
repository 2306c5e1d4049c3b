"""The bearing activity against distance alone: Fig. 9's curves of both in one figure,
and per campaign (a noise sweep's ``summary.csv``) the share of trials ending near the
goal and the mean time to the closest approach.

Nothing here runs a trial: the curves are ``hopper-noise-scale curve``'s tables and the
campaigns ``hopper-demo --experiment noise-sweep``'s summaries (docs/experiments.md,
"The bearing activity against distance alone").
"""

from __future__ import annotations

import csv
import math
from pathlib import Path

import numpy as np

from hopper_sim.analysis.goal_score import sigma_stats
from hopper_sim.common.paper import NEAR_M
from hopper_sim.science.noise.curve import draw, sigma_axis


def read_rows(path: Path) -> list[dict]:
    """A CSV's rows, numbers as floats where they parse (the rest as text)."""

    def value(v: str):
        try:
            return float(v)
        except ValueError:
            return v

    with open(path, newline="") as f:
        return [{k: value(v) for k, v in r.items()} for r in csv.DictReader(f)]


def _mean_se(x: np.ndarray) -> tuple[float, float]:
    x = x[np.isfinite(x)]
    if not len(x):
        return math.nan, math.nan
    se = float(np.std(x, ddof=1) / math.sqrt(len(x))) if len(x) > 1 else math.nan
    return float(np.mean(x)), se


def campaign_table(label: str, rows: list[dict], near_m: float = NEAR_M) -> list[dict]:
    """Per sigma of a campaign's summary rows: trials; the share ending within
    ``near_m`` m of the goal (final distance) and the share coming within it at some
    time (minimum distance); the mean time to the closest approach (s, +- standard
    error); the average and minimum distance (m, means: ``goal_score.sigma_stats``). A
    summary written before the time of the closest approach was recorded has no such
    column: NaN."""
    out = []
    for s, st in sigma_stats(rows).items():
        rs = [r for r in rows if float(r["sigma"]) == s]
        col = {k: np.array([float(r.get(k, math.nan)) for r in rs])
               for k in ("final_distance_m", "min_distance_m", "min_distance_time_s")}  # fmt: skip
        t_mean, t_se = _mean_se(col["min_distance_time_s"])
        out.append({
            "activity": label, "sigma": s, "trials": st.trials,
            "ends_near_share": float(np.mean(col["final_distance_m"] <= near_m)),
            "comes_near_share": float(np.mean(col["min_distance_m"] <= near_m)),
            "closest_time_s": t_mean, "closest_time_se_s": t_se,
            "avg_m": st.avg_m, "min_m": st.min_m,
        })  # fmt: skip
    return out


COLORS = ("C0", "C3", "C2", "C1", "C4", "C5", "C6", "C7", "C8", "C9")
TWO_ACTIVITIES = "Fig. 9 for two activities: the goal's bearing (Sec. 5) and k/d (Eq. 14)"


def plot_curves(
    path: Path, curves: dict[str, list[dict]], gain: float, title: str = TWO_ACTIVITIES
) -> None:
    """Fig. 9's average and minimum distance (mean +- standard error) over sigma, one
    line per activity or setting (``curves``: label -> ``noise.curve.table`` rows, up to
    ``len(COLORS)``), the paper's four sigmas marked; the axis is the paper's sigma under
    the noise gain ``gain``."""
    if len(curves) > len(COLORS):
        raise ValueError(f"{len(curves)} curves: at most {len(COLORS)} in one figure")
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(10.0, 4.0), sharey=True)
    for ax, key, what in ((axes[0], "avg_m", "average distance"),
                          (axes[1], "min_m", "minimum distance")):  # fmt: skip
        for (label, tab), c in zip(curves.items(), COLORS, strict=False):
            n = int(min(r["trials"] for r in tab))
            draw(ax, tab, key, f"{label} ({n} trials a point)", c)
        sigma_axis(ax, gain)
        ax.set_title(what)
    axes[0].set_ylabel("distance to the goal (m)")
    axes[0].legend(fontsize=8)
    fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
