"""The goal-approach score: how far a noise sweep's summaries are from Fig. 9's shape
(no rclpy, no physics).

Fig. 9 (Sec. 4.2): over 20 trials per sigma, sigma = 150 gives the lowest average and
minimum distance to the goal; Fig. 8 adds the ladder: at sigma 50 omega stays in the
first well, at 200 it alternates often. Each statement is one hinge term, 0 where it
holds and growing with how far it misses (metres for the distance terms, a fraction
for the ladder), so that a search can follow it:

==========================  =========================================================
term                        penalty
==========================  =========================================================
``avg150_below_50``         max(0, avg(150) - avg(50) + margin), m
``avg150_below_100``        max(0, avg(150) - avg(100) + margin), m
``min150_below_50``         max(0, min(150) - min(50) + margin), m
``min150_below_100``        max(0, min(150) - min(100) + margin), m
``avg150_vs_200``           max(0, avg(150) - avg(200) - spread), m
``min150_vs_200``           max(0, min(150) - min(200) - spread), m
``still_at_50``             share of sigma-50 trials with any attractor switch
``switching_at_200``        max(0, 1 - median switches(200) / ``switches_200``)
==========================  =========================================================

avg(s) is the mean over the trials of each trial's average distance (m), min(s) the mean
of each trial's minimum distance (m); ``spread`` is the standard error of the difference
of the two means (the trials' spread); ``margin`` (m) asks for a clear win.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from hopper_sim.common.paper import PAPER_SIGMAS as SIGMAS  # the four the score compares

TERMS = (
    "avg150_below_50",
    "avg150_below_100",
    "min150_below_50",
    "min150_below_100",
    "avg150_vs_200",
    "min150_vs_200",
    "still_at_50",
    "switching_at_200",
)  # the module doc's


@dataclass(frozen=True)
class SigmaStats:
    """One sigma's trials: count, average distance (mean and standard error over the
    trials, m), minimum distance (mean and standard error, m), median switches."""

    sigma: float
    trials: int
    avg_m: float
    avg_se_m: float
    min_m: float
    min_se_m: float
    switches_median: float
    switched_share: float  # share of trials with at least one switch


@dataclass(frozen=True)
class GoalScore:
    terms: dict[str, float]
    stats: dict[float, SigmaStats]

    @property
    def total(self) -> float:
        return float(sum(self.terms.values()))

    @property
    def holds(self) -> bool:
        """Every statement of Figs. 8-9 holds (every term 0)."""
        return all(v == 0.0 for v in self.terms.values())

    def lines(self) -> list[str]:
        """Every term and every sigma's figures, one line each (what the tools print)."""
        out = [
            f"sigma {s.sigma:g}: {s.trials} trials, average {s.avg_m:.3f} +- {s.avg_se_m:.3f} m, "
            f"minimum {s.min_m:.3f} +- {s.min_se_m:.3f} m, switches median {s.switches_median:g}"
            for s in self.stats.values()
        ]
        out += [f"  {name}: {value:.4f}" for name, value in self.terms.items()]
        out.append(f"  total: {self.total:.4f} ({'holds' if self.holds else 'does not hold'})")
        return out


def _se(values: np.ndarray) -> float:
    return float(np.std(values, ddof=1) / math.sqrt(len(values))) if len(values) > 1 else 0.0


def sigma_stats(rows: list[dict]) -> dict[float, SigmaStats]:
    """Per sigma, from summary rows (``sigma``, ``mean_distance_m``, ``min_distance_m``,
    ``switches``: the columns of ``summary.csv``)."""
    by: dict[float, list[dict]] = {}
    for r in rows:
        by.setdefault(float(r["sigma"]), []).append(r)
    out = {}
    for sigma in sorted(by):
        rs = by[sigma]
        avg = np.array([float(r["mean_distance_m"]) for r in rs])
        mins = np.array([float(r["min_distance_m"]) for r in rs])
        sw = np.array([float(r["switches"]) for r in rs])
        out[sigma] = SigmaStats(
            sigma, len(rs), float(avg.mean()), _se(avg), float(mins.mean()), _se(mins),
            float(np.median(sw)), float(np.mean(sw > 0)),
        )  # fmt: skip
    return out


def goal_score(rows: list[dict], margin_m: float = 0.02, switches_200: float = 20.0) -> GoalScore:
    """Score summary rows of a sweep over the four sigmas of ``SIGMAS`` (module doc).

    ``margin_m`` (m): how much lower sigma 150 must be than 50 and 100; ``switches_200``:
    the median switch count at sigma 200 that counts as "alternates often" (Fig. 8d)."""
    st = sigma_stats(rows)
    missing = [s for s in SIGMAS if s not in st]
    if missing:
        raise ValueError(f"no trials at sigma {', '.join(f'{s:g}' for s in missing)}")
    s50, s100, s150, s200 = (st[s] for s in SIGMAS)

    def spread(a: float, b: float) -> float:
        return math.hypot(a, b)

    values = (  # in TERMS' order
        max(0.0, s150.avg_m - s50.avg_m + margin_m),
        max(0.0, s150.avg_m - s100.avg_m + margin_m),
        max(0.0, s150.min_m - s50.min_m + margin_m),
        max(0.0, s150.min_m - s100.min_m + margin_m),
        max(0.0, s150.avg_m - s200.avg_m - spread(s150.avg_se_m, s200.avg_se_m)),
        max(0.0, s150.min_m - s200.min_m - spread(s150.min_se_m, s200.min_se_m)),
        s50.switched_share,
        max(0.0, 1.0 - s200.switches_median / switches_200),
    )
    # every sigma swept, the axis past Sec. 4.2's four included
    return GoalScore(dict(zip(TERMS, values, strict=True)), st)
