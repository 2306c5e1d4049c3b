"""The experiments a campaign runs (no rclpy): which jobs a characterization, a noise
sweep or a grid makes, and what is done with them, in one registry (``EXPERIMENTS``,
``--experiment``'s choices besides ``trial``).

Each ``Experiment`` says how its jobs come from a ``Setting`` (the command line's
values), whether each trial draws its Fig. 8 as it ends, whether it can record the lean
streams (the characterization reads the tip at its full rate), whether it needs a grid,
and which analysis of
``analysis.campaign_analysis`` reads its output directory.
"""

from __future__ import annotations

import itertools
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from pathlib import Path

from hopper_sim.common.paper import PAPER_SIGMAS
from hopper_sim.common.run_layout import ARM_LABEL as CONTROL
from hopper_sim.common.seeds import trial_seed
from hopper_sim.launch.jobs import Job

TRIAL = "trial"  # run_demo's one recorded trial: no campaign, not in the registry


def noise_sweep_jobs(
    sigmas: Iterable[float],
    trials: int,
    duration_s: float,
    extra: dict[str, dict] | None = None,
    tag: str = "",
) -> list[Job]:
    """``trials`` trials at each sigma (rad/s^2), ``duration_s`` s each; ``tag`` goes into
    every run's name (sigma<S>[_<tag>]_trial<K>)."""
    # Trial-major order: a campaign stopped halfway has every sigma equally far along.
    jobs = []
    mid = f"_{tag}" if tag else ""
    for k in range(trials):
        for sigma in sigmas:
            seed = trial_seed(sigma, k)
            overrides = {role: dict(v) for role, v in (extra or {}).items()}
            overrides.setdefault("asm", {}).update(sigma=float(sigma), seed=seed)
            overrides.setdefault("sim", {}).update(duration_s=float(duration_s))
            name = f"sigma{sigma:g}{mid}_trial{k:02d}"
            jobs.append(Job(name, "asm", overrides, {"trial": str(k)}))
    return jobs


def grid_jobs(
    sigmas: Iterable[float],
    grid: dict[str, list[float]],
    trials: int,
    duration_s: float,
    extra: dict[str, dict] | None = None,
) -> list[Job]:
    """The noise sweep repeated at every point of ``grid`` (ASM parameter -> values).
    Seeds depend on (sigma, trial) only: every grid point sees the same noise draws, so
    cells differ by the parameter, not by luck (common random numbers)."""
    names = list(grid)
    jobs = []
    for point in itertools.product(*(grid[n] for n in names)):
        setting = dict(zip(names, point, strict=True))
        tag = "_".join(f"{n}{v:g}" for n, v in setting.items())
        extra_here = {role: dict(v) for role, v in (extra or {}).items()}
        extra_here.setdefault("asm", {}).update(setting)
        for job in noise_sweep_jobs(sigmas, trials, duration_s, extra_here, tag):
            job.labels.update({n: f"{v:g}" for n, v in setting.items()})
            jobs.append(job)
    return jobs


def characterize_jobs(
    omegas: Iterable[float], duration_s: float, extra: dict[str, dict] | None = None
) -> list[Job]:
    """One constant-omega trial at each of ``omegas`` (rad/s), ``duration_s`` s each."""
    jobs = []
    for w in omegas:
        overrides = {role: dict(v) for role, v in (extra or {}).items()}
        overrides.setdefault("constant", {}).update(omega_rad_s=float(w))
        overrides.setdefault("sim", {}).update(duration_s=float(duration_s))
        jobs.append(Job(f"omega{w:06.2f}", "constant", overrides, {}))
    return jobs


def control_of(job: Job) -> Job:
    """``job``'s control: the same noise seed and body, its ASM the control of the job's
    (``asm_params.control_overrides``: A held at k / d0, d0 the start's distance from its
    goal; docs/guidance.md)."""
    import math

    from hopper_asm.asm_params import control_overrides
    from hopper_sim.nodes.sim_params import sim_params

    sim = job.overrides.get("sim", {})
    goal = sim_params(**{k: v for k, v in sim.items() if k.startswith("goal_")})
    d0 = math.hypot(goal["goal_x_m"], goal["goal_y_m"])
    overrides = {role: dict(v) for role, v in job.overrides.items()}
    overrides["asm"] = control_overrides(job.overrides.get("asm"), d0)
    name = job.name.replace("_trial", "_control_trial", 1)
    return Job(name, job.controller, overrides, {**job.labels, CONTROL: "1"})


def with_controls(jobs: list[Job]) -> list[Job]:
    """Each job (labelled the feedback) followed by its control (``control_of``)."""
    out = []
    for job in jobs:
        job.labels[CONTROL] = "0"
        out += [job, control_of(job)]
    return out


@dataclass
class Setting:
    """An experiment's values from the command line."""

    duration_s: float
    extra: dict[str, dict] = field(default_factory=dict)  # role -> overrides of every job
    sigmas: tuple[float, ...] = PAPER_SIGMAS
    trials: int = 1
    omegas: tuple[float, ...] = ()
    grid: dict[str, list[float]] = field(default_factory=dict)
    control: bool = False  # each trial's control beside it (``with_controls``)


def _analyse_characterization(out: Path, setting: Setting, known: dict) -> list[dict]:
    from hopper_sim.analysis.campaign_analysis import analyse_characterization

    return analyse_characterization(out, out)


def _analyse_sweep(out: Path, setting: Setting, known: dict) -> list[dict]:
    from hopper_sim.analysis.campaign_analysis import analyse

    if setting.control:
        return _analyse_grid(out, setting, known)
    return analyse(out, out, known=known)


def _said_characterization(out: Path, _setting: Setting, _rows: list[dict], wall_s: float) -> str:
    return f"{out / 'characterization.csv'} and Figs. 4-6 ({wall_s:.0f} s)"


def _said_sweep(out: Path, setting: Setting, rows: list[dict], wall_s: float) -> str:
    if setting.control:
        return _said_grid(out, setting, rows, wall_s)
    return f"{len(rows)} trials, {out / 'summary.csv'}, Figs. 8-10 ({wall_s:.0f} s)"


def _said_advantage(out: Path) -> str:
    """The advantage lines of a campaign with controls (``advantage.csv``)."""
    from hopper_sim.analysis.campaign_analysis import read_advantage

    rows = read_advantage(out)
    return "".join(
        f"\n  sigma {r['sigma']:g}{r['where']}: the feedback's advantage "
        f"{r['advantage_m']:+.3f} +- {r['advantage_se_m']:.3f} m (control minus feedback, "
        f"{r['pairs']} pairs)"
        for r in rows
    )


def _said_grid(out: Path, setting: Setting, cells: list[dict], wall_s: float) -> str:
    b = cells[0]
    best = ", ".join(f"{n} = {b[n]:g}" for n in _grid_names(setting))
    return (
        f"{len(cells)} cells, {out / 'grid.csv'}, {out / 'fig_grid.png'} ({wall_s:.0f} s)\n"
        f"  best: sigma = {b['sigma']:g}, {best}: average distance "
        f"{b['mean_distance_m']:.3f} m, minimum {b['min_distance_m']:.3f} m, "
        f"unstable {b['unstable_pct']:.0f} % ({b['trials']} trials)"
    ) + (_said_advantage(out) if setting.control else "")


def _grid_names(setting: Setting) -> list[str]:
    """The grid's parameters, and the arm where the controls run."""
    return [*setting.grid, *([CONTROL] if setting.control else [])]


def _analyse_grid(out: Path, setting: Setting, known: dict) -> list[dict]:
    from hopper_sim.analysis.campaign_analysis import analyse_grid

    return analyse_grid(out, out, _grid_names(setting), known=known, control=setting.control)


@dataclass(frozen=True)
class Experiment:
    name: str  # its --experiment choice
    what: str  # what it measures, for a help text
    jobs: Callable[[Setting], list[Job]]
    # its analysis over the campaign's output directory: rows (a sweep's), cells (a
    # grid's, best first) or the characterization's; ``known``: the runs summarised
    # where they ran (``analysis.campaign_analysis.analyse``'s)
    analyse: Callable[[Path, Setting, dict], list[dict]]
    # what its analysis wrote, as a line: (out, setting, the analysis's rows, wall s)
    said: Callable[[Path, Setting, list[dict], float], str]
    trial_figure: bool = False  # each trial's Fig. 8 drawn as it ends
    lean: bool = True  # may record the lean streams
    needs_grid: bool = False  # at least one --grid NAME=V1,V2
    controllable: bool = False  # --control: each trial's control beside it


EXPERIMENTS = {
    e.name: e
    for e in (
        Experiment(
            "characterize",
            "constant-omega runs: Sec. 3.2, Figs. 4-6",
            lambda s: characterize_jobs(s.omegas, s.duration_s, s.extra),
            _analyse_characterization,
            _said_characterization,
            lean=False,  # Fig. 4 needs the tip at 100 Hz, lean samples it once a period
        ),
        Experiment(
            "noise-sweep",
            "trials at each sigma: Sec. 4.2, Figs. 8-10",
            lambda s: noise_sweep_jobs(s.sigmas, s.trials, s.duration_s, s.extra),
            _analyse_sweep,
            _said_sweep,
            trial_figure=True,
            controllable=True,
        ),
        Experiment(
            "grid",
            "the noise sweep at every point of ASM parameter values: grid.csv",
            lambda s: grid_jobs(s.sigmas, s.grid, s.trials, s.duration_s, s.extra),
            _analyse_grid,
            _said_grid,
            needs_grid=True,
            controllable=True,
        ),
    )
}
CHOICES = (TRIAL, *EXPERIMENTS)  # --experiment's


def experiment_jobs(name: str, setting: Setting) -> list[Job]:
    """The jobs of experiment ``name``, each trial's Fig. 8 set as the experiment says."""
    experiment = EXPERIMENTS[name]
    jobs = experiment.jobs(setting)
    if setting.control and experiment.controllable:
        jobs = with_controls(jobs)
    for job in jobs:
        job.figure = experiment.trial_figure
    return jobs
