"""Many trials, each its own node graph on its own ROS domain (no rclpy import): the
campaign's public face, its rooms beside it.

| room | holds |
|---|---|
| ``out_lock`` | one campaign at a time in an output directory (``hold_out_dir``, ``Busy``) |
| ``jobs`` | a trial to run (``Job``), its digest, ``is_complete``, its ``TrialSpec`` |
| ``job_run`` | one trial run, as processes or in a worker; its deadline and outcome |
| ``executors`` | where the trials run: ``jobs`` at a time here, or on Dask (``run_campaign``) |
| ``experiments`` | which jobs a characterization, a noise sweep or a grid makes (``EXPERIMENTS``) |

A trial whose run directory holds ``outcome.yaml`` with status finished (of its digest)
is complete and is not run again (resumable). Each outcome also holds its bag check
(done once, as the trial ends), the wall time of its phases (``phases_s``: the
campaign's breakdown) and the trial's summary row, made where it ran
(``launch.live_summary``).
"""

from __future__ import annotations

from hopper_sim.common.run_layout import LOCK_FILE, OUTCOME_FILE
from hopper_sim.launch.executors import run_campaign
from hopper_sim.launch.experiments import characterize_jobs, grid_jobs, noise_sweep_jobs
from hopper_sim.launch.job_run import Stopped, TrialLate, run_job, trial_deadline_s
from hopper_sim.launch.jobs import Job, figure_path, is_complete, job_digest
from hopper_sim.launch.out_lock import Busy, hold_out_dir

__all__ = [
    "LOCK_FILE",
    "OUTCOME_FILE",
    "Busy",
    "Job",
    "Stopped",
    "TrialLate",
    "characterize_jobs",
    "figure_path",
    "grid_jobs",
    "hold_out_dir",
    "is_complete",
    "job_digest",
    "noise_sweep_jobs",
    "run_campaign",
    "run_job",
    "trial_deadline_s",
]
