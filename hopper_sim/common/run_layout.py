"""The names of a run directory and of a campaign's output directory: one home for the
files every layer reads or writes there (no rclpy, no I/O).

A run directory (one trial)::

    <run>/params/<role>.yaml      each node's parameters as it ran
    <run>/logs/<node>.log         each process's log
    <run>/logs/sim_timing.yaml    the simulator's timing report (SIM_TIMING_FILE)
    <run>/<run>_0.mcap            the bag, metadata.yaml beside it
    <run>/outcome.yaml            a campaign's record of the trial (OUTCOME_FILE)

A campaign's output directory: its run directories, each trial's Fig. 8 beside them
(``trajectory_figure``), ``campaign_timing.yaml`` (CAMPAIGN_TIMING_FILE), the tables
and figures of its analysis, and ``.campaign.lock`` (LOCK_FILE).
"""

from __future__ import annotations

from pathlib import Path

PARAMS_DIR = "params"  # in a run directory: each node's parameter file as it ran
LOGS_DIR = "logs"  # in a run directory: the processes' logs and the timing report
SIM_TIMING_FILE = "sim_timing.yaml"  # in LOGS_DIR: the sim node's settle and loop wall s
OUTCOME_FILE = "outcome.yaml"  # in a run directory: a campaign trial's outcome
CAMPAIGN_TIMING_FILE = "campaign_timing.yaml"  # in --out: when it ran and was analysed
# The output directory's lock (its holder's pid inside): kept after the campaign, since
# removing it would let a third campaign lock a new file while a second holds the old one.
LOCK_FILE = ".campaign.lock"
# A campaign with controls (--control): each trial's arm, a label in its bag's custom data
# (a number, as a grid's parameters are: 0 the feedback, 1 its control), and the
# feedback's advantage over its control, in --out.
ARM_LABEL = "control"
ADVANTAGE_FILE = "advantage.csv"
TRAJECTORY_SUFFIX = "_trajectory.png"  # a campaign trial's Fig. 8: <out>/<name><suffix>


def logs_dir(run_dir: Path) -> Path:
    """Where a trial's processes write their logs."""
    return Path(run_dir) / LOGS_DIR


def sim_timing_path(run_dir: Path) -> Path:
    """The simulator's timing report of the trial in ``run_dir``."""
    return logs_dir(run_dir) / SIM_TIMING_FILE


def trajectory_figure(out: Path, name: str) -> Path:
    """Fig. 8 of the campaign trial ``name`` in the campaign's ``out``."""
    return Path(out) / f"{name}{TRAJECTORY_SUFFIX}"
