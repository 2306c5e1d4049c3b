"""The map of the searched volume: where, if anywhere, the paper's contrast holds.

Fig. 9's first claim is that sigma 150 brings the robot closer to the goal than sigma 50
(average and minimum distance). ``hopper-goal-search map`` measures that contrast over
the search's box (``config/goal_search.yaml``: the unknowns and their ranges) on the
tuning seeds, in two parts:

- **the volume**: ``points`` bodies of a scrambled Sobol sequence over the whole box
  (scipy.stats.qmc, seed ``seed``): the share of the box where sigma 150 beats sigma 50
  in both figures by ``margin_m``, with its 95 % Wilson interval, over the whole box and
  over the part that keeps Sec. 3.2's statements (under the search's gate); the
  influence of each unknown (Spearman's rho of the contrast against it); and the screen's
  proxies of the bodies where the contrast holds against those where it does not;
- **the slice**: a ``steps`` x ``steps`` grid over the two most influential unknowns,
  the others at the centre (the search's best candidate): the contrast as a picture.

Every trial goes into the search's ``trials.jsonl`` (the same keys: a trial the search or
another map ran is not run again, and a stopped map resumes); the points into
``map.csv``, the picture into ``map.png``.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
from scipy.stats import qmc, spearmanr

from hopper_sim.analysis.goal_score import sigma_stats
from hopper_sim.body.robot_params import RobotParams
from hopper_sim.common.cells import write_rows
from hopper_sim.science.box import Box
from hopper_sim.science.goal.candidates import bodies_of, candidate_id, find_candidate, seeds
from hopper_sim.science.goal.evaluate import probe_tasks, sweep_tasks
from hopper_sim.science.goal.store import TrialStore, executor, run_tasks
from hopper_sim.science.goal.tables import csv_row

CONTRAST = (50.0, 150.0)  # Fig. 9: sigma 150 closer to the goal than sigma 50
PROXY_COLUMNS = ["fast_travel_deg", "fast_radius_m", "fast_speed_mm_s", "slow_heading_sd_deg",
                 "slow_turn_deg", "slow_speed_mm_s"]  # fmt: skip


def sobol_points(cfg: dict, n: int, seed: int) -> list[dict]:
    """``n`` scrambled Sobol points over the box of ``cfg['search']`` (searched values)."""
    box = Box.of(cfg["search"])
    u = qmc.Sobol(len(box.names), scramble=True, seed=seed).random(n)
    return [box.values(row) for row in u]


def slice_points(cfg: dict, centre: dict, axes: tuple[str, str], steps: int) -> list[dict]:
    """A ``steps`` x ``steps`` grid over the two ``axes`` (their whole ranges), every other
    unknown at ``centre``'s value."""
    (a, b), box = axes, cfg["search"]
    ga, gb = np.linspace(*box[a], steps), np.linspace(*box[b], steps)
    return [{**centre, a: float(va), b: float(vb)} for vb in gb for va in ga]


def measure(pool, base: RobotParams, cfg: dict, cands: list[dict], store) -> list[dict]:
    """Per body: its statements, proxies and the contrast's two sigmas on the tuning seeds
    (no gate: the map covers the statements' failures too)."""
    rows, bodies = bodies_of(base, cands)
    trials = [(s, seed) for s, _t, seed in seeds(cfg, held_out=False) if s in CONTRAST]
    tasks = probe_tasks(bodies, cfg)
    for r in rows:
        if r["cid"] in bodies:
            tasks.update(sweep_tasks(r, bodies[r["cid"]], cfg, trials))
    run_tasks(pool, tasks, store)
    for r in rows:
        if r["cid"] in bodies:
            r.update(contrast(r["cid"], store, trials, cfg))
    return rows


def contrast(cid: str, store, trials: list[tuple], cfg: dict) -> dict:
    """One body's figures: statements, proxies, average and minimum distance at each of
    the contrast's sigmas, their differences (m, 150 less 50) and whether 150 wins."""
    st, px = store.rows[(cid, "statements", None, None)], store.rows[(cid, "proxies", None, None)]
    out = {"statements": st.get("statements", math.nan), "note": st.get("error", "")}
    out.update({k: px.get(k, math.nan) for k in PROXY_COLUMNS})
    runs = [store.rows[(cid, "trial", s, seed)] for s, seed in trials]
    if any("error" in t for t in runs):
        return {**out, "note": next(t["error"] for t in runs if "error" in t)}
    stats = sigma_stats(runs)
    lo, hi = (stats[s] for s in CONTRAST)
    margin = cfg["score"]["margin_m"]
    out.update(
        avg_50_m=lo.avg_m, min_50_m=lo.min_m, avg_150_m=hi.avg_m, min_150_m=hi.min_m,
        switches_150=hi.switches_median, d_avg_m=hi.avg_m - lo.avg_m, d_min_m=hi.min_m - lo.min_m,
    )  # fmt: skip
    out["beats"] = int(out["d_avg_m"] < -margin and out["d_min_m"] < -margin)
    return out


def wilson(k: int, n: int, z: float = 1.96) -> tuple[float, float]:
    """The 95 % Wilson score interval of a share k / n."""
    if n == 0:
        return (math.nan, math.nan)
    p, d = k / n, 1 + z * z / n
    c, h = (p + z * z / (2 * n)) / d, z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / d
    return (max(0.0, c - h), min(1.0, c + h))


def influence(rows: list[dict], names: list[str]) -> dict[str, float]:
    """|Spearman's rho| of the contrast (average distance, 150 less 50) against each
    unknown over the volume's bodies, largest first."""
    ok = [r for r in rows if "d_avg_m" in r]
    y = [r["d_avg_m"] for r in ok]
    rho = {}
    for k in names:
        xs = [r[k] for r in ok]
        constant = len(set(xs)) < 2 or len(set(y)) < 2  # no ranking to correlate: none
        rho[k] = 0.0 if constant else abs(float(spearmanr(xs, y).statistic))
    return dict(sorted(rho.items(), key=lambda kv: -kv[1]))


def summary_lines(vol: list[dict], names: list[str], gate: float) -> list[str]:
    """The volume's findings as text: the shares, the influence, the proxies."""
    ok = [r for r in vol if "beats" in r]
    kept = [r for r in ok if r["statements"] <= gate]
    lines = []
    for label, rs in (("the whole box", ok), ("the statements' part", kept)):
        k = sum(r["beats"] for r in rs)
        lo, hi = wilson(k, len(rs))
        lines.append(
            f"sigma 150 beats sigma 50 on {k} of {len(rs)} bodies of {label}: "
            f"{(k / len(rs) if rs else math.nan):.0%} (95 % {lo:.0%}-{hi:.0%})"
        )
    lines.append("influence on the contrast (|Spearman rho|): " + ", ".join(
        f"{k} {v:.2f}" for k, v in influence(ok, names).items()))  # fmt: skip
    for key in PROXY_COLUMNS:
        med = [[r[key] for r in ok if r["beats"] == b and math.isfinite(r[key])] for b in (1, 0)]
        med = [float(np.median(m)) if m else math.nan for m in med]
        lines.append(f"  {key}: median {med[0]:.3g} where 150 beats 50, {med[1]:.3g} elsewhere")
    return lines


def write_csv(path: Path, rows: list[dict], names: list[str]) -> None:
    cols = ["part", "cid", *names, "statements", "avg_50_m", "min_50_m", "avg_150_m",
            "min_150_m", "d_avg_m", "d_min_m", "beats", "switches_150", *PROXY_COLUMNS,
            "note"]  # fmt: skip
    # the unknowns to the last bit: a map id read back (``score --candidate``) is the body
    # the map ran
    write_rows(path, [csv_row(r, set(names)) for r in rows], cols, extra="ignore")


def plot(path: Path, vol: list[dict], sl: list[dict], axes: tuple[str, str], steps: int) -> None:
    """The slice's contrast (average distance, 150 less 50, m) over the two axes, the
    volume's bodies projected on it (filled: 150 beats 50)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    a, b = axes
    fig, ax = plt.subplots(figsize=(6.4, 5.0))
    z = np.array([r.get("d_avg_m", math.nan) for r in sl], float).reshape(steps, steps)
    lim = np.nanmax(np.abs(z)) if np.isfinite(z).any() else 1.0
    xs, ys = sorted({r[a] for r in sl}), sorted({r[b] for r in sl})
    im = ax.pcolormesh(xs, ys, z, shading="nearest", cmap="RdBu_r", vmin=-lim, vmax=lim)
    fig.colorbar(im, ax=ax, label="avg distance, sigma 150 less 50 (m): blue, 150 closer")
    for beats, face in ((1, "k"), (0, "none")):
        pts = [r for r in vol if r.get("beats") == beats]
        label = f"volume: 150 {'beats' if beats else 'does not beat'} 50"
        xy = ([r[a] for r in pts], [r[b] for r in pts])
        ax.scatter(*xy, s=22, facecolors=face, edgecolors="k", label=label)
    ax.set_xlabel(a)
    ax.set_ylabel(b)
    ax.set_title("Fig. 9's contrast, tuning seeds", fontsize=10)
    ax.legend(fontsize=7, loc="upper right")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def run_map(out: Path, cfg: dict, base: RobotParams, points: int, steps: int, seed: int,
            centre: str, jobs: int, scheduler=None, log=print) -> None:  # fmt: skip
    """``hopper-goal-search map``: the volume (``points`` Sobol bodies, scramble ``seed``),
    then the slice (``steps`` x ``steps`` about candidate ``centre`` of ``out``), on
    ``jobs`` workers (or the Dask ``scheduler``), then map.csv, map.png and the findings."""
    names = list(cfg["search"])
    store = TrialStore(out / "trials.jsonl")
    out.mkdir(parents=True, exist_ok=True)
    with executor(jobs, scheduler) as pool:
        vol = measure(pool, base, cfg, sobol_points(cfg, points, seed), store)
        ranked = list(influence([r for r in vol if "d_avg_m" in r], names))
        axes = (ranked[0], ranked[1])
        middle = find_candidate(out, cfg, centre)
        sl = measure(pool, base, cfg, slice_points(cfg, middle, axes, steps), store)
    rows = [{"part": "volume", **r} for r in vol] + [{"part": "slice", **r} for r in sl]
    write_csv(out / "map.csv", rows, names)
    plot(out / "map.png", vol, sl, axes, steps)
    log("\n".join(summary_lines(vol, names, cfg["statements"]["gate"])))
    log(f"slice over {axes[0]} x {axes[1]}, the rest at {candidate_id(middle)}: "
        f"150 beats 50 on {sum(r.get('beats', 0) for r in sl)} of {len(sl)} points")  # fmt: skip
    log(f"wrote {out / 'map.csv'} and {out / 'map.png'}")
