"""The paper's figures from analysed trials (matplotlib, Agg): Fig. 8 per trial
(omega(t) with the attractors, the xy path with heading arrows), Fig. 9 (distances and %
unstable against sigma), Fig. 10 (joint density of omega and d), Figs. 4-6 (the
characterization) and the grid campaign's figure."""

from __future__ import annotations

import math
import threading
from pathlib import Path

import numpy as np

from hopper_sim.analysis.trials import Trial
from hopper_sim.common.param_spec import role_file

ARROW_EVERY_S = 50.0  # Fig. 8: robot orientation sampled every 50 s
BANDS_RAD_S = (20.0, 35.0, 50.0)  # Sec. 3.2 / Fig. 4: the red lines between behaviours
FIG5_STILL_RAD_S = 10.0  # Fig. 5's first example; the others are the ASM's attractors


def fig5_omegas() -> tuple[float, ...]:
    """Fig. 5's examples (rad/s): a still run and the attractors (asm_node.yaml's)."""
    return (FIG5_STILL_RAD_S, *map(float, role_file("asm")["attractors_rad_s"]))


def _plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def preload() -> None:
    """matplotlib's pyplot (Agg) imported now (a campaign's, while its trials run)."""
    _plt()


def fig_trial(trial: Trial, path: Path) -> None:
    """Fig. 8 style: omega(t) with the attractors; xy path with heading arrows every 50 s.
    Thread-safe: a campaign's threads each draw their trial's (a process a trial)."""
    with _TRIAL_FIGURE_LOCK:  # one figure a process, and pyplot is not thread-safe
        _draw_trial(trial, path)


def _draw_trial(trial: Trial, path: Path) -> None:
    fig, ax_w, ax_xy = _trial_axes()
    t_w, w = (trial.t_w, trial.omega) if trial.omega else (trial.t_cmd, trial.cmd)
    ax_w.plot(t_w, w, lw=0.6, color="tab:blue")
    for a in trial.attractors:
        ax_w.axhline(a, color="tab:red", lw=1.0)
    ax_w.set(xlabel="t (s)", ylabel="omega (rad/s)", title=_title(trial))
    if trial.xy:
        xy = np.array(trial.xy)
        ax_xy.plot(xy[:, 0], xy[:, 1], lw=0.8, color="tab:blue")
        t_pose = np.array(trial.t_pose)
        for ts in np.arange(0.0, t_pose[-1] + 1e-9, ARROW_EVERY_S):
            i = int(np.argmin(np.abs(t_pose - ts)))
            h = trial.heading[i]
            ax_xy.annotate(
                "",
                xy=(xy[i, 0] + 0.06 * math.cos(h), xy[i, 1] + 0.06 * math.sin(h)),
                xytext=(xy[i, 0], xy[i, 1]),
                arrowprops={"arrowstyle": "->", "color": "k"},
            )
    if trial.goal is not None:
        ax_xy.plot(*trial.goal, "r*", ms=12, label="goal")
    ax_xy.plot(0, 0, "ko", ms=4, label="start")
    ax_xy.set(xlabel="x (m)", ylabel="y (m)", aspect="equal")
    ax_xy.legend(loc="best", fontsize=8)
    fig.savefig(path, dpi=120)


# Fig. 8's figure, made once a process and emptied for each trial: a new one made its
# axes' ticks again (0.19-0.21 s a figure against 0.13-0.17; a campaign's worker draws
# one a trial). The same pixels as a new figure's (tests/unit/test_figures.py).
_TRIAL_FIGURE: list = []
_TRIAL_FIGURE_LOCK = threading.Lock()


def _trial_axes():
    """Fig. 8's figure and its two axes, empty: no line, arrow, legend or title left."""
    if not _TRIAL_FIGURE:
        fig, (ax_w, ax_xy) = _plt().subplots(1, 2, figsize=(11, 4.2))
        # Fixed margins, not tight_layout (which draws the figure once more to measure
        # it): 0.19 s a figure against 0.30, the same look.
        fig.subplots_adjust(left=0.06, right=0.985, bottom=0.12, top=0.93, wspace=0.2)
        _TRIAL_FIGURE.extend((fig, ax_w, ax_xy))
        return fig, ax_w, ax_xy
    fig, *axes = _TRIAL_FIGURE
    for ax in axes:
        for artist in [*ax.lines, *ax.texts]:
            artist.remove()
        if ax.get_legend() is not None:
            ax.get_legend().remove()
        ax.set_title("")
        ax.relim()
        ax.autoscale()  # the limits of what is drawn next, as a new axes' are
    return fig, *axes


def _title(trial: Trial) -> str:
    s = trial.number("sigma")
    head = f"sigma = {s:g}" if math.isfinite(s) else trial.custom.get("controller", "")
    return head + ("" if trial.report.complete else " (partial bag)")


def fig_noise(rows: list[dict], path: Path) -> None:
    """Fig. 9 style: mean and minimum distance (mean +- std over trials) and % unstable."""
    plt = _plt()
    sigmas = sorted({r["sigma"] for r in rows if math.isfinite(r["sigma"])})
    fig, axes = plt.subplots(1, 3, figsize=(12, 3.6))
    for ax, key, label in (
        (axes[0], "mean_distance_m", "average distance (m)"),
        (axes[1], "min_distance_m", "minimum distance (m)"),
    ):
        vals = [[r[key] for r in rows if r["sigma"] == s] for s in sigmas]
        ax.errorbar(
            sigmas,
            [np.mean(v) for v in vals],
            yerr=[np.std(v) for v in vals],
            marker="o",
            capsize=4,
        )
        ax.set(xlabel="sigma", ylabel=label)
    unstable = [100.0 * np.mean([r["unstable"] for r in rows if r["sigma"] == s]) for s in sigmas]
    axes[2].bar(sigmas, unstable, width=20)
    axes[2].set(xlabel="sigma", ylabel="unstable (%)", ylim=(0, 100))
    # fixed margins, as fig_trial's: a campaign's analysis draws this with its workers idle
    fig.subplots_adjust(left=0.06, right=0.985, bottom=0.15, top=0.95, wspace=0.3)
    fig.savefig(path, dpi=120)
    plt.close(fig)


def fig_density(trials: list[Trial], path: Path) -> None:
    """Fig. 10 style: joint density of omega and d over all times of all trials, per sigma."""
    plt = _plt()
    by_sigma: dict[float, list[Trial]] = {}
    for t in trials:
        if math.isfinite(t.number("sigma")) and t.omega:
            by_sigma.setdefault(t.number("sigma"), []).append(t)
    sigmas = sorted(by_sigma)
    if not sigmas:
        return
    cols = min(2, len(sigmas))
    rows_n = math.ceil(len(sigmas) / cols)
    fig, axes = plt.subplots(rows_n, cols, figsize=(5.5 * cols, 4.2 * rows_n), squeeze=False)
    for ax, s in zip(axes.flat, sigmas, strict=False):
        w, d = [], []
        for t in by_sigma[s]:
            dist = dict(zip(t.t_d, t.d, strict=True))
            for tw, om in zip(t.t_w, t.omega, strict=True):
                if tw in dist:
                    w.append(om)
                    d.append(dist[tw])
        h = ax.hist2d(w, d, bins=(60, 40), range=((0, 80), (0, 2.5)), density=True, cmap="jet")
        fig.colorbar(h[3], ax=ax)
        ax.set(xlabel="omega (rad/s)", ylabel="d (m)", title=f"sigma = {s:g}")
    for ax in list(axes.flat)[len(sigmas) :]:
        ax.axis("off")
    fig.subplots_adjust(  # fixed margins, as fig_noise's (a row of panels is 4.2 in tall)
        left=0.08, right=0.98, bottom=0.5 / (4.2 * rows_n), top=1 - 0.35 / (4.2 * rows_n),
        wspace=0.25, hspace=0.35 if rows_n > 1 else 0.2,
    )  # fmt: skip
    fig.savefig(path, dpi=120)
    plt.close(fig)


# ---------------------------------------------------------------------- characterization
def fig_characterization(rows: list[dict], out: Path) -> None:
    """Figs. 4-6: tip amplitudes, example trajectories, D_m / theta_m / phi_m vs omega."""
    plt = _plt()
    w = np.array([r["omega_rad_s"] for r in rows])

    def bands(ax):
        for b in BANDS_RAD_S:
            ax.axvline(b, color="r", lw=0.8)

    fig, ax = plt.subplots(figsize=(6.5, 4))
    for key, lab in (("amp_x_m", "x"), ("amp_y_m", "y"), ("amp_z_m", "z")):
        ax.plot(w, [1e3 * r[key] for r in rows], marker="o", ms=3, label=lab)
    bands(ax)
    ax.set(xlabel="omega (rad/s)", ylabel="dominant amplitude of the tip (mm)")
    ax.legend()
    fig.tight_layout()
    fig.savefig(out / "fig4_tip_amplitudes.png", dpi=120)
    plt.close(fig)

    # One panel each, in mm, equal axes scaled to that run: the slow runs move a
    # hundredth of the fast one and vanish on a shared scale.
    omegas = fig5_omegas()
    fig, axes = plt.subplots(1, len(omegas), figsize=(4 * len(omegas), 4))
    for ax, target in zip(axes, omegas, strict=True):
        r = min(rows, key=lambda r: abs(r["omega_rad_s"] - target))
        xy = 1e3 * np.asarray(r["trajectory"]).reshape(-1, 2)
        if len(xy):
            ax.plot(xy[:, 0], xy[:, 1])
            ax.plot(xy[0, 0], xy[0, 1], "ko", ms=4)
        ax.set(
            xlabel="x (mm)", ylabel="y (mm)", aspect="equal", adjustable="datalim",
            title=f"omega = {r['omega_rad_s']:g} rad/s, 10 s",
        )  # fmt: skip
    fig.tight_layout()
    fig.savefig(out / "fig5_trajectories.png", dpi=120)
    plt.close(fig)

    fig, axes = plt.subplots(1, 3, figsize=(13, 3.8))
    for ax, (m, sd, lab, scale) in zip(
        axes,
        (
            ("D_m_m", "sigma_D_m", "D_m (mm per 1 s)", 1e3),
            ("theta_m_rad", "sigma_theta_rad", "theta_m (rad)", 1.0),
            ("phi_m_rad", "sigma_phi_rad", "phi_m (rad)", 1.0),
        ),
        strict=True,
    ):
        ax.errorbar(
            w,
            [scale * r[m] for r in rows],
            yerr=[scale * r[sd] for r in rows],
            marker="o",
            ms=3,
            capsize=2,
        )
        bands(ax)
        ax.set(xlabel="omega (rad/s)", ylabel=lab)
    fig.tight_layout()
    fig.savefig(out / "fig6_motion.png", dpi=120)
    plt.close(fig)


def fig_grid(cells: list[dict], names: list[str], path: Path) -> None:
    """Average distance against sigma, one line per grid setting (error bars: std)."""
    plt = _plt()
    fig, ax = plt.subplots(figsize=(6.5, 4))
    settings = sorted({tuple(c[n] for n in names) for c in cells})
    for setting in settings:
        cs = sorted(
            (c for c in cells if tuple(c[n] for n in names) == setting), key=lambda c: c["sigma"]
        )
        ax.errorbar(
            [c["sigma"] for c in cs],
            [c["mean_distance_m"] for c in cs],
            yerr=[c["std_mean_distance_m"] for c in cs],
            marker="o",
            capsize=3,
            label=", ".join(f"{n} = {v:g}" for n, v in zip(names, setting, strict=True)),
        )
    best = cells[0]
    ax.plot(best["sigma"], best["mean_distance_m"], "k*", markersize=14, label="best")
    ax.set(xlabel="sigma", ylabel="average distance (m)")
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
