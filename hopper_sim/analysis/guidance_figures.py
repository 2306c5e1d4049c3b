"""The figures of a guidance measurement (``science.guidance``): the distance per goal
bearing as a polar figure, and Fig. 9 over the bearings, the feedback beside its control.
Both take the rows of ``science.guidance.score.table`` (dicts; ``goal`` an index or
``all``)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

ARMS = (("feedback", "distance feedback (A = k/d)", "C0"),
        ("control", "control (A held at the start's k/d)", "C3"))  # fmt: skip


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def plot_polar(path: Path, tab: list[dict], goals: list[tuple[float, float]]) -> None:
    """Per sigma a polar panel: angle the goal's bearing from the start, radius the
    average distance over the trials (m) for each arm; the start distance dotted (inside
    it: the arm ends up nearer that goal on average than it started)."""
    plt = _pyplot()
    sigmas = sorted({r["sigma"] for r in tab})
    fig, axes = plt.subplots(1, len(sigmas), subplot_kw={"projection": "polar"},
                             figsize=(max(3.3 * len(sigmas), 6.4), 4.2), squeeze=False)  # fmt: skip
    theta = np.array([math.atan2(g[1], g[0]) for g in goals])
    order = np.argsort(theta)
    d0 = math.hypot(*goals[0])
    for ax, s in zip(axes[0], sigmas, strict=True):
        rows = {r["goal"]: r for r in tab if r["sigma"] == s and r["goal"] != "all"}
        if len(rows) < len(goals):
            continue
        for arm, label, c in ARMS:
            r = np.array([rows[j][f"{arm}_avg_m"] for j in range(len(goals))])[order]
            ax.plot(np.append(theta[order], theta[order][0]), np.append(r, r[0]), "o-",
                    color=c, ms=3, lw=1.2, label=label)  # fmt: skip
        ring = np.linspace(0, 2 * math.pi, 100)
        ax.plot(ring, np.full_like(ring, d0), ":", color="0.5", lw=1)
        allr = next(r for r in tab if r["sigma"] == s and r["goal"] == "all")
        ax.set_title(f"sigma {s:g}: advantage {allr['advantage_m']:+.2f} "
                     f"+- {allr['advantage_se_m']:.2f} m", fontsize=9)  # fmt: skip
        ax.set_rlim(0, max(2.5, ax.get_rmax()))
        ax.tick_params(labelsize=7)
    handles, labels = axes[0][0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="lower center", ncol=2, fontsize=8, frameon=False)
    fig.suptitle("Average distance to a goal at each bearing from the start\n"
                 f"(dotted: the start's {d0:.2f} m)", fontsize=9)  # fmt: skip
    fig.tight_layout(rect=(0, 0.07, 1, 1))
    fig.savefig(path, dpi=110)
    plt.close(fig)


def plot_fig9(path: Path, tab: list[dict]) -> None:
    """Fig. 9 over all bearings: average and minimum distance (mean +- standard error)
    against sigma, for each arm."""
    plt = _pyplot()
    rows = sorted((r for r in tab if r["goal"] == "all"), key=lambda r: r["sigma"])
    sig = np.array([r["sigma"] for r in rows])
    fig, axes = plt.subplots(1, 2, figsize=(9.0, 3.8), sharey=True)
    for ax, key, name in zip(axes, ("avg", "min"), ("average", "minimum"), strict=True):
        for arm, label, c in ARMS:
            m = np.array([r[f"{arm}_{key}_m"] for r in rows])
            se = np.array([r[f"{arm}_{key}_se_m"] for r in rows])
            ax.errorbar(sig, m, yerr=se, color=c, marker="o", ms=4, capsize=3, label=label)
        ax.axhline(math.sqrt(2.0), color="0.6", ls=":", lw=1)
        ax.set_xlabel("sigma (Sec. 4.2)")
        ax.set_title(f"{name} distance, over all goal bearings", fontsize=10)
    axes[0].set_ylabel("distance to the goal (m)")
    axes[0].legend(fontsize=8)
    n = rows[0]["feedback_trials"] if rows else 0
    fig.suptitle(f"Fig. 9 with the goal all around the start ({n} trials a point and arm; "
                 "bars: standard error over seeds)", fontsize=10)  # fmt: skip
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def plot_plane(path: Path, rows: list[dict]) -> None:
    """The feedback's advantage over all goals (m, control minus feedback) on the k x sigma
    plane, each cell annotated with its value and standard error; blue: the feedback
    helps."""
    plt = _pyplot()
    ks = sorted({r["k"] for r in rows})
    sig = sorted({r["sigma"] for r in rows})
    grid = np.full((len(ks), len(sig)), np.nan)
    for r in rows:
        grid[ks.index(r["k"]), sig.index(r["sigma"])] = r["advantage_m"]
    lim = max(0.05, float(np.nanmax(np.abs(grid))))
    fig, ax = plt.subplots(figsize=(1.4 * len(sig) + 2.0, 0.9 * len(ks) + 1.8))
    im = ax.imshow(grid, cmap="RdBu", vmin=-lim, vmax=lim, origin="lower", aspect="auto")
    for r in rows:
        i, j = ks.index(r["k"]), sig.index(r["sigma"])
        ax.text(j, i, f"{r['advantage_m']:+.2f}\n+-{r['advantage_se_m']:.2f}", ha="center",
                va="center", fontsize=7)  # fmt: skip
    ax.set_xticks(range(len(sig)), [f"{s:g}" for s in sig])
    ax.set_yticks(range(len(ks)), [f"{k:g}" for k in ks])
    ax.set_xlabel("sigma (Sec. 4.2)")
    ax.set_ylabel("k (Eq. 14)")
    fig.colorbar(im, ax=ax, label="advantage (m): control minus feedback")
    ax.set_title("The feedback's advantage over all goal bearings", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
