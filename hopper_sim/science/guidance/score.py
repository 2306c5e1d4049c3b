"""What a guidance measurement says: per sigma, arm and goal (and over all goals), the
average and minimum distance, the share of trials within each ``near_m`` at some time and
the time of that first approach; and the feedback's advantage, control minus feedback.

Every standard error is over seeds: per seed, the figure (or the difference of the two
arms) averaged over the goals it is taken on, then the spread of those over the seeds.
The control's goals share one path a seed, so the goals of a seed are not independent
draws; a seed is.
"""

from __future__ import annotations

import math

import numpy as np

from hopper_sim.common.seeds import trial_seed
from hopper_sim.science.guidance.run import kind
from hopper_sim.science.guidance.statements import starts_8b
from hopper_sim.science.guidance.trials import Arm

ALL = "all"  # the row over every goal


def _se(x) -> float:
    x = np.asarray(x, dtype=float)
    return float(x.std(ddof=1) / math.sqrt(len(x))) if len(x) > 1 else math.nan


def figures(store_rows: dict, label: str, sigma: float, seeds, bearings: int):
    """``{arm: array [seed, goal] of the per-goal dicts}`` of one setting and sigma; a
    task not stored yet (or failed) is None."""
    out = {}
    for arm in Arm:
        grid = []
        for seed in seeds:
            row = []
            for j in range(bearings):
                k = kind(arm, j) if arm is Arm.FEEDBACK else kind(arm)
                r = store_rows.get((label, k, float(sigma), seed))
                row.append(None if r is None or "goals" not in r else r["goals"][str(j)])
            grid.append(row)
        out[arm] = grid
    return out


def _arm_stats(by_seed: list[list[dict]], near_m) -> dict:
    """Average and minimum distance (m, mean over the trials, standard error over the
    seeds' means), the shares within ``near_m`` and the mean first-approach times (s)."""
    cells = [c for seed in by_seed for c in seed]
    out = {"trials": len(cells)}
    for key, name in (("mean_m", "avg"), ("min_m", "min")):
        out[f"{name}_m"] = float(np.mean([c[key] for c in cells]))
        out[f"{name}_se_m"] = _se([np.mean([c[key] for c in seed]) for seed in by_seed])
    for r in near_m:
        times = [c[f"first_{r:g}_s"] for c in cells if c[f"first_{r:g}_s"] is not None]
        out[f"within_{r:g}_share"] = len(times) / len(cells)
        out[f"first_{r:g}_s"] = float(np.mean(times)) if times else math.nan
    return out


def table(store_rows: dict, label: str, cfg: dict, sigmas, seeds) -> list[dict]:
    """One row per sigma and goal (``goal`` its index; ``all``: every goal), both arms'
    figures side by side (``feedback_*``, ``control_*``) and the advantage (m) with its
    standard error over seeds; only seeds whose every task is stored are counted."""
    b, near = int(cfg["bearings"]), tuple(cfg["near_m"])
    rows = []
    for s in sigmas:
        fig = figures(store_rows, label, s, seeds, b)
        done = [
            i for i in range(len(seeds)) if all(c is not None for arm in Arm for c in fig[arm][i])
        ]
        if not done:
            continue
        for j in [*range(b), ALL]:
            goals = range(b) if j == ALL else [j]
            row = {"sigma": float(s), "goal": j, "seeds": len(done)}
            for arm in Arm:
                by_seed = [[fig[arm][i][g] for g in goals] for i in done]
                row.update({f"{arm.value}_{k}": v for k, v in _arm_stats(by_seed, near).items()})
            diff = [np.mean([fig[Arm.CONTROL][i][g]["mean_m"] - fig[Arm.FEEDBACK][i][g]["mean_m"]
                             for g in goals]) for i in done]  # fmt: skip
            row.update(advantage_m=float(np.mean(diff)), advantage_se_m=_se(diff))
            rows.append(row)
    return rows


def lines(tab: list[dict], goals, near_m) -> list[str]:
    """The table as text, a line per sigma and goal."""
    out = []
    for r in tab:
        where = (
            "all goals" if r["goal"] == ALL else "goal ({:+.2f}, {:+.2f})".format(*goals[r["goal"]])
        )
        arms = "; ".join(
            f"{a.value} avg {r[f'{a.value}_avg_m']:.3f} min {r[f'{a.value}_min_m']:.3f} "
            + " ".join(f"<{n:g} m {r[f'{a.value}_within_{n:g}_share']:.0%}" for n in near_m)
            for a in Arm
        )
        out.append(
            f"sigma {r['sigma']:g}, {where}, {r['seeds']} seeds: {arms}; advantage "
            f"{r['advantage_m']:+.3f} +- {r['advantage_se_m']:.3f} m"
        )
    return out


def fig8b_line(store_rows: dict, label: str, cfg: dict, sigmas, trials) -> str | None:
    """Fig. 8b's statement (``statements.starts_8b``) on the feedback's stored trials at
    its sigma, as a line; None where that sigma was not measured."""
    st = cfg["statements"]["starts_8b"]
    sigma = float(st["sigma"])
    if sigma not in [float(s) for s in sigmas]:
        return None
    seeds = {trial_seed(sigma, t) for t in trials}
    sw = [r["switches"] for k, r in store_rows.items()
          if k[0] == label and k[2] == sigma and k[3] in seeds and "goals" in r
          and k[1].startswith(Arm.FEEDBACK.value)]  # fmt: skip
    s8 = starts_8b(sw, st)
    return (f"Fig. 8b at sigma {sigma:g}: {s8['starts_8b_share']:.0%} of {len(sw)} feedback "
            f"trials reach the second well (holds: {s8['starts_8b_holds']}, "
            f"band {st['share']})")  # fmt: skip
