"""Offline analysis from bags alone (no ROS graph, no rclpy): ``python -m hopper_sim.analysis
BAG_OR_DIR --out DIR``.

Per trial: trajectory, d(t), omega(t), A(t), and the metrics of ``trial_metrics`` (the
same code the live recorder runs, fed the messages in the bag's order, so the numbers are
the live ones). Over a directory of trials (a campaign): ``summary.csv`` (one row per
trial), Fig. 8 (omega(t) with the attractors and the xy trajectory with heading arrows
every 50 s) per trial, Fig. 9 (mean distance, minimum distance and % unstable against
sigma) and Fig. 10 (joint density of omega and d per sigma). Messages are decoded with
the schemas stored in the bag (mcap_ros2), not with installed message packages.
"""

from __future__ import annotations

import argparse
import csv
import math
import sys
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from mcap.records import Schema
from mcap_ros2.decoder import DecoderFactory

from hopper_sim import topics
from hopper_sim.bag_reader import BagError, ReadReport, read_bag
from hopper_sim.trial_metrics import TrialMetrics

SUMMARY_COLUMNS = [
    "sigma",
    "trial",
    "seed",
    "unstable",
    "unstable_time_s",
    "mean_distance_m",
    "min_distance_m",
    "final_distance_m",
    "switches",
    "duration_s",
    "bag",
]
ARROW_EVERY_S = 50.0  # Fig. 8: robot orientation sampled every 50 s


@dataclass
class Trial:
    bag: Path
    report: ReadReport
    custom: dict
    metrics: TrialMetrics = field(default_factory=TrialMetrics)
    t_d: list = field(default_factory=list)  # s, one per counted reading
    d: list = field(default_factory=list)  # m
    t_w: list = field(default_factory=list)  # s, AsmState stamps
    omega: list = field(default_factory=list)  # rad/s
    activity: list = field(default_factory=list)
    attractors: list = field(default_factory=list)
    t_pose: list = field(default_factory=list)
    xy: list = field(default_factory=list)
    heading: list = field(default_factory=list)
    t_cmd: list = field(default_factory=list)
    cmd: list = field(default_factory=list)
    t_tip: list = field(default_factory=list)  # only with load_trial(..., tip=True)
    tip: list = field(default_factory=list)

    def number(self, key: str, default=math.nan) -> float:
        try:
            return float(self.custom[key])
        except (KeyError, TypeError, ValueError):
            return default

    @property
    def label(self) -> str:
        return self.bag.name


def _stamp_s(msg) -> float:
    return msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9


def load_trial(bag: str | Path, tip: bool = False) -> Trial:
    """Read one trial's bag; a damaged bag gives a partial trial (report says so).
    ``tip`` also decodes the 100 Hz tip states (for the characterization FFT)."""
    report = ReadReport()
    factory = DecoderFactory()
    decoders: dict[str, object] = {}
    wanted = {
        topics.GOAL_DISTANCE,
        topics.ASM_STATE,
        topics.TRIAL_STATUS,
        topics.POSE,
        topics.ROTOR_COMMAND,
    } | ({topics.TIP_STATE} if tip else set())
    trial = Trial(Path(bag), report, {})
    for m in read_bag(bag, report):
        name = m.topic.name
        if name not in wanted:
            continue
        dec = decoders.get(name)
        if dec is None:
            schema = Schema(
                id=len(decoders) + 1,
                name=m.topic.type,
                encoding="ros2msg",
                data=m.topic.definition.encode(),
            )
            dec = decoders[name] = factory.decoder_for("cdr", schema)
        try:
            msg = dec(m.data)
        except Exception as e:  # a payload that does not decode ends the usable part
            report.complete = False
            report.problems.append(f"{name}: undecodable payload ({type(e).__name__})")
            break
        _feed(trial, name, msg)
    trial.custom = report.custom_data
    return trial


def _feed(trial: Trial, name: str, msg) -> None:
    t = _stamp_s(msg)
    ns = msg.header.stamp.sec * 10**9 + msg.header.stamp.nanosec
    if name == topics.GOAL_DISTANCE:
        if trial.metrics.on_distance(ns, msg.distance_m):
            trial.t_d.append(t)
            trial.d.append(msg.distance_m)
    elif name == topics.ASM_STATE:
        trial.metrics.on_basin(ns, msg.nearest_attractor)
        trial.t_w.append(t)
        trial.omega.append(msg.omega_rad_s)
        trial.activity.append(msg.activity)
        trial.attractors = list(msg.attractors_rad_s)
    elif name == topics.TRIAL_STATUS:
        trial.metrics.on_status(msg.phase, ns)
    elif name == topics.POSE:
        if not trial.t_pose or t > trial.t_pose[-1]:
            q = msg.pose.orientation
            trial.t_pose.append(t)
            trial.xy.append((msg.pose.position.x, msg.pose.position.y))
            trial.heading.append(2 * math.atan2(q.z, q.w))
    elif name == topics.ROTOR_COMMAND:
        trial.t_cmd.append(t)
        trial.cmd.append(msg.omega_rad_s)
    elif name == topics.TIP_STATE:
        trial.t_tip.append(t)
        trial.tip.append((msg.position.x, msg.position.y, msg.position.z))


def summary_row(trial: Trial) -> dict:
    m = trial.metrics
    return {
        "sigma": trial.number("sigma"),
        "trial": int(trial.number("trial", -1)),
        "seed": int(trial.number("seed", -1)),
        "unstable": int(m.unstable),
        "unstable_time_s": m.unstable_time_s,
        "mean_distance_m": m.mean_distance_m,
        "min_distance_m": m.min_distance_m,
        "final_distance_m": m.distance_m,
        "switches": m.switches,
        "duration_s": trial.t_d[-1] if trial.t_d else math.nan,
        "bag": str(trial.bag) + ("" if trial.report.complete else " (partial)"),
    }


def write_summary(rows: list[dict], path: Path, extra_columns: list[str] | None = None) -> None:
    with open(path, "w", newline="") as f:
        w = csv.DictWriter(f, SUMMARY_COLUMNS + (extra_columns or []))
        w.writeheader()
        for r in rows:
            w.writerow({k: f"{v:.6g}" if isinstance(v, float) else v for k, v in r.items()})


# ---------------------------------------------------------------------------- figures
def _plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def fig_trial(trial: Trial, path: Path) -> None:
    """Fig. 8 style: omega(t) with the attractors; xy path with heading arrows every 50 s."""
    plt = _plt()
    fig, (ax_w, ax_xy) = plt.subplots(1, 2, figsize=(11, 4.2))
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
    goal = (1.0, 1.0)
    ax_xy.plot(*goal, "r*", ms=12, label="goal")
    ax_xy.plot(0, 0, "ko", ms=4, label="start")
    ax_xy.set(xlabel="x (m)", ylabel="y (m)", aspect="equal")
    ax_xy.legend(loc="best", fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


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
    fig.tight_layout()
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
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


# ---------------------------------------------------------------------- characterization
BANDS_RAD_S = (20.0, 35.0, 50.0)  # Sec. 3.2 / Fig. 4: the red lines between behaviours
FIG5_OMEGAS = (10.0, 27.5, 42.5)  # Fig. 5's examples


def characterization_rows(trials: list[Trial]) -> list[dict]:
    from hopper_sim.characterize import characterization_row

    rows = []
    for t in sorted(trials, key=lambda t: t.number("omega_rad_s")):
        row = characterization_row(
            t.number("omega_rad_s"), t.t_pose, t.xy, t.heading, t.t_tip, t.tip, t.metrics.unstable
        )
        row["trajectory"] = np.array(t.xy)
        rows.append(row)
    return rows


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
    fig, axes = plt.subplots(1, len(FIG5_OMEGAS), figsize=(4 * len(FIG5_OMEGAS), 4))
    for ax, target in zip(axes, FIG5_OMEGAS, strict=True):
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


def analyse_characterization(path: Path, out: Path, figures: bool = True) -> list[dict]:
    from hopper_sim.characterize import write_csv

    trials = [load_trial(b, tip=True) for b in find_bags(path)]
    trials = [t for t in trials if t.custom.get("controller") == "constant"]
    if not trials:
        raise BagError(f"{path}: no constant-omega runs found")
    rows = characterization_rows(trials)
    out.mkdir(parents=True, exist_ok=True)
    write_csv(rows, out / "characterization.csv")
    if figures:
        fig_characterization(rows, out)
    return rows


# ---------------------------------------------------------------------------- entry
def find_bags(path: Path) -> list[Path]:
    """A bag directory, a bare .mcap, or a directory whose subdirectories are bags."""
    if path.is_file() or (path / "metadata.yaml").is_file() or any(path.glob("*.mcap")):
        return [path]
    return sorted(
        p
        for p in path.iterdir()
        if p.is_dir() and ((p / "metadata.yaml").is_file() or any(p.glob("*.mcap")))
    )


def analyse(
    path: Path, out: Path, figures: bool = True, extra_columns: list[str] | tuple = ()
) -> list[dict]:
    """``extra_columns``: more values from the bags' custom data (e.g. a grid's k)."""
    bags = find_bags(path)
    if not bags:
        raise BagError(f"{path}: no bags found")
    out.mkdir(parents=True, exist_ok=True)
    trials, rows = [], []
    for bag in bags:
        trial = load_trial(bag)
        if not trial.report.complete:
            print(f"analysis: {bag}: {trial.report.describe()}", file=sys.stderr)
        trials.append(trial)
        rows.append(summary_row(trial) | {n: trial.number(n) for n in extra_columns})
        if figures:
            fig_trial(trial, out / f"{trial.label}_trajectory.png")
    write_summary(rows, out / "summary.csv", list(extra_columns))
    if figures and len(trials) > 1:
        fig_noise(rows, out / "fig9_noise.png")
        fig_density(trials, out / "fig10_density.png")
    return rows


GRID_COLUMNS = [
    "trials",
    "mean_distance_m",
    "std_mean_distance_m",
    "min_distance_m",
    "unstable_pct",
]


def grid_cells(rows: list[dict], names: list[str]) -> list[dict]:
    """Per (sigma, grid setting): the trials' mean of the average and of the minimum
    distance, and the % unstable (Fig. 9's three criteria). ``rows`` carry the grid
    parameters as columns; best first (lowest average distance, the paper's criterion)."""
    cells: dict[tuple, list[dict]] = {}
    for r in rows:
        cells.setdefault((r["sigma"], *(r[n] for n in names)), []).append(r)
    out = []
    for key, rs in cells.items():
        mean_d = [r["mean_distance_m"] for r in rs]
        out.append(
            {
                "sigma": key[0],
                **dict(zip(names, key[1:], strict=True)),
                "trials": len(rs),
                "mean_distance_m": float(np.mean(mean_d)),
                "std_mean_distance_m": float(np.std(mean_d)),
                "min_distance_m": float(np.mean([r["min_distance_m"] for r in rs])),
                "unstable_pct": 100.0 * float(np.mean([r["unstable"] for r in rs])),
            }
        )
    return sorted(out, key=lambda c: (c["mean_distance_m"], c["min_distance_m"]))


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


def analyse_grid(path: Path, out: Path, names: list[str], figures: bool = True) -> list[dict]:
    """A grid campaign: summary.csv over every trial, grid.csv per cell (best first)."""
    rows = analyse(path, out, figures=False, extra_columns=names)
    for r in rows:
        for n in names:
            if not math.isfinite(r[n]):
                raise BagError(f"{r['bag']}: no grid parameter '{n}' in the bag's custom data")
    cells = grid_cells(rows, names)
    with open(out / "grid.csv", "w", newline="") as f:
        w = csv.DictWriter(f, ["sigma", *names, *GRID_COLUMNS])
        w.writeheader()
        for c in cells:
            w.writerow({k: f"{v:.6g}" if isinstance(v, float) else v for k, v in c.items()})
    if figures:
        fig_grid(cells, names, out / "fig_grid.png")
    return cells


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("bag", type=Path, help="a bag directory or .mcap, or a directory of bags")
    ap.add_argument("--out", type=Path, required=True)
    ap.add_argument("--no-figures", action="store_true")
    ap.add_argument(
        "--characterization",
        action="store_true",
        help="constant-omega runs: characterization.csv and Figs. 4-6",
    )
    args = ap.parse_args(argv)
    try:
        if args.characterization:
            analyse_characterization(args.bag, args.out, not args.no_figures)
            print(f"wrote {args.out / 'characterization.csv'}")
            return 0
        rows = analyse(args.bag, args.out, not args.no_figures)
    except BagError as e:
        print(f"hopper_sim.analysis: {e}", file=sys.stderr)
        return 2
    for r in rows:
        print(
            f"{r['bag']}: mean {r['mean_distance_m']:.3f} m, min {r['min_distance_m']:.3f} m, "
            f"switches {r['switches']}, unstable {r['unstable']}"
        )
    print(f"wrote {args.out / 'summary.csv'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
