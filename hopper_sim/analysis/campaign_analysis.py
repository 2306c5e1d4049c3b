"""The analysis of a campaign's output directory from its bags alone (no ROS graph, no
rclpy): the library behind ``hopper-analyze`` (``analysis.cli``) and run_demo's
experiments (``launch.experiments``).

Per trial: trajectory, d(t), omega(t), A(t), and the metrics of ``trial_metrics`` (the
same code the live recorder runs, fed the messages in the bag's order, so the numbers are
the live ones). Over a directory of trials (a campaign): ``summary.csv`` (one row per
trial), Fig. 8 (omega(t) with the attractors and the xy trajectory with heading arrows
every 50 s) per trial, Fig. 9 (mean distance, minimum distance and % unstable against
sigma) and Fig. 10 (joint density of omega and d per sigma); a grid's ``grid.csv``; the
characterization's ``characterization.csv`` and Figs. 4-6. Messages are decoded with the
schemas stored in the bag (mcap_ros2), not with installed message packages.
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np

from hopper_sim.analysis.figures import (
    fig_characterization,
    fig_density,
    fig_grid,
    fig_noise,
    fig_trial,
)
from hopper_sim.analysis.trials import (
    SERIES_FILE,
    characterization_rows,
    find_bags,
    grid_cells,
    known_trial,
    load_trial,
    summary_row,
    write_summary,
)
from hopper_sim.common.cells import write_rows
from hopper_sim.common.run_layout import ADVANTAGE_FILE, trajectory_figure
from hopper_sim.common.run_layout import ARM_LABEL as ARM
from hopper_sim.recording.bag_reader import BagError

PROG = "hopper-analyze"  # the name its warnings go under


def warn(trial) -> None:
    """A line on stderr for a bag read as a partial result, one for a damaged or untrue
    metadata.yaml (the numbers are the MCAP files': a tool that trusts that file would not
    see the bag so)."""
    if not trial.report.complete:
        print(f"{PROG}: {trial.bag}: {trial.report.describe()}", file=sys.stderr)
    if trial.report.metadata:
        print(f"{PROG}: warning: {trial.report.metadata_warning()}", file=sys.stderr)


def _reading(bags: list[Path], progress: bool):
    """``bags``, with a bar of the bags read where ``progress`` and stderr is a terminal
    (tqdm's disable=None: quiet into a pipe or a log)."""
    if not progress:
        return bags
    from tqdm import tqdm

    return tqdm(bags, desc="reading bags", unit="bag", disable=None)


def analyse_characterization(
    path: Path, out: Path, figures: bool = True, progress: bool = False
) -> list[dict]:
    from hopper_sim.analysis.characterization import write_csv

    trials = [load_trial(b, tip=True) for b in _reading(find_bags(path), progress)]
    trials = [t for t in trials if t.custom.get("controller") == "constant"]
    if not trials:
        raise BagError(f"{path}: no constant-omega runs found")
    for t in trials:
        warn(t)
    rows = characterization_rows(trials)
    out.mkdir(parents=True, exist_ok=True)
    write_csv(rows, out / "characterization.csv")
    if figures:
        fig_characterization(rows, out)
    return rows


def analyse(
    path: Path,
    out: Path,
    figures: bool = True,
    extra_columns: list[str] | tuple = (),
    known: dict[Path, dict] | None = None,
    progress: bool = False,
) -> list[dict]:
    """``extra_columns``: more values from the bags' custom data (e.g. a grid's k).
    ``known``: bag -> {"summary": its row but the bag's path, "custom": its custom data},
    the runs a campaign's worker analysed as their trials ended, from the bytes their
    recorder wrote (``summary_row`` of the same feed: the same row), their bags checked
    complete and their Fig. 8 drawn then: such a bag is not read again (its Fig. 10
    series come from ``SERIES_FILE``). ``progress``: a bar of the bags read, on a
    terminal."""
    bags = find_bags(path)
    if not bags:
        raise BagError(f"{path}: no bags found")
    known = {b: k for b, k in (known or {}).items() if (b / SERIES_FILE).is_file()}
    trials = [known_trial(b, known[b]["custom"]) if b in known else load_trial(b)
              for b in _reading(bags, progress)]  # fmt: skip
    for t in trials:  # nothing is written before every bag has something to analyse
        if t.bag not in known and t.report.messages == 0:
            raise BagError(f"{t.bag}: no readable message ({t.report.describe()})")
    out.mkdir(parents=True, exist_ok=True)
    rows = []
    for trial in trials:
        if trial.bag in known:
            row = dict(known[trial.bag]["summary"]) | {"bag": str(trial.bag)}
        else:
            warn(trial)
            row = summary_row(trial)
            if figures:
                fig_trial(trial, trajectory_figure(out, trial.label))
        rows.append(row | {n: trial.number(n) for n in extra_columns})
    write_summary(rows, out / "summary.csv", list(extra_columns))
    if figures and len(trials) > 1:
        fig_noise(rows, out / "fig9_noise.png")
        fig_density(trials, out / "fig10_density.png")
    return rows


def advantage(rows: list[dict], names: list[str]) -> list[dict]:
    """Per sigma and setting of the grid's ``names`` (the arm's left out): the feedback's
    advantage over its control (m, control minus feedback in average distance), mean
    and standard error over the trials whose both arms ended, paired by trial number."""
    groups: dict[tuple, dict] = {}
    for r in rows:
        key = (r["sigma"], *(r[n] for n in names if n != ARM))
        groups.setdefault(key, {}).setdefault(r["trial"], {})[int(r[ARM])] = r["mean_distance_m"]
    out = []
    for key, by_trial in sorted(groups.items()):
        d = np.array([t[1] - t[0] for t in by_trial.values() if 0 in t and 1 in t])
        if len(d):
            se = float(d.std(ddof=1) / math.sqrt(len(d))) if len(d) > 1 else math.nan
            where = "".join(f", {n} = {v:g}" for n, v in zip(
                [n for n in names if n != ARM], key[1:], strict=True))  # fmt: skip
            out.append({"sigma": key[0], "where": where, "pairs": len(d),
                        "advantage_m": float(d.mean()), "advantage_se_m": se})  # fmt: skip
    return out


def read_advantage(out: Path) -> list[dict]:
    """``advantage.csv`` of a campaign's directory, its numbers as numbers."""
    import csv

    with open(out / ADVANTAGE_FILE) as f:
        rows = list(csv.DictReader(f))
    nums = ("sigma", "pairs", "advantage_m", "advantage_se_m")
    return [{k: (float(v) if k in nums else v) for k, v in r.items()} for r in rows]


def analyse_grid(
    path: Path,
    out: Path,
    names: list[str],
    figures: bool = True,
    known: dict | None = None,
    control: bool = False,
) -> list[dict]:
    """A grid campaign: summary.csv over every trial, grid.csv per cell (best first);
    ``known`` as ``analyse``'s; ``control``: the arm among ``names`` (its label), and the
    feedback's advantage per sigma and setting in ``advantage.csv``."""
    cols = [*names, "trial"] if control else names
    rows = analyse(path, out, figures=False, extra_columns=cols, known=known)
    for r in rows:
        for n in names:
            if not math.isfinite(r[n]):
                raise BagError(f"{r['bag']}: no grid parameter '{n}' in the bag's custom data")
    cells = grid_cells(rows, names)  # keys: sigma, the names, then GRID_COLUMNS
    write_rows(out / "grid.csv", cells)
    if control:
        write_rows(out / ADVANTAGE_FILE, advantage(rows, names))
    if figures:
        fig_grid(cells, names, out / "fig_grid.png")
    return cells
