"""A campaign's job (no rclpy): one trial to run (``Job``), what its result depends on
(``job_digest``), whether its run directory already holds it (``is_complete``), and the
trial it describes (``job_spec``)."""

from __future__ import annotations

import hashlib
from dataclasses import dataclass, field
from pathlib import Path

import yaml

from hopper_sim.body.robot_params import DEFAULT_ROBOT_YAML
from hopper_sim.common.contract import Composition, Status
from hopper_sim.common.run_layout import OUTCOME_FILE, trajectory_figure
from hopper_sim.launch.trial_runner import TrialSpec, node_params, share_sim_values


@dataclass
class Job:
    name: str  # run directory name, unique in the campaign
    controller: str = "asm"
    overrides: dict[str, dict] = field(default_factory=dict)
    labels: dict[str, str] = field(default_factory=dict)
    # How the trial's nodes run (run_demo's experiments: composed); not part of the digest:
    # both record the same messages.
    composition: Composition = Composition.PROCESSES
    # Fig. 8 drawn as the trial ends, into the campaign's directory (a noise sweep's, in
    # a worker: its analysis then reads no bag); not part of the digest either
    figure: bool = False


def job_digest(job: Job) -> str:
    """What a trial's result depends on: every node's resolved parameters (the YAML
    defaults and the job's overrides) and the robot model file's text. A complete run
    with another digest is stale (say, after a recalibration) and is run again."""
    roles = {"recorder", job.controller, "sim"} - {"none"}
    overrides = share_sim_values(job.overrides, [job.controller])
    resolved = {r: node_params(r, overrides.get(r)) for r in sorted(roles)}
    model = resolved["sim"]["model_file"] or str(DEFAULT_ROBOT_YAML)
    text = yaml.safe_dump(
        {"controller": job.controller, "params": resolved, "labels": job.labels}, sort_keys=True
    )
    return hashlib.sha256(text.encode() + Path(model).read_bytes()).hexdigest()[:16]


def is_complete(run_dir: Path, job: Job | None = None) -> bool:
    """``run_dir`` holds a finished trial (of ``job``'s digest, given a job)."""
    try:
        outcome = yaml.safe_load((run_dir / OUTCOME_FILE).read_text())
        if outcome["status"] != Status.FINISHED.value:
            return False
        return job is None or outcome.get("digest") == job_digest(job)
    except (OSError, yaml.YAMLError, KeyError, TypeError):
        return False


def figure_path(job: Job, out: Path) -> Path | None:
    """Where ``job``'s Fig. 8 goes in the campaign's ``out`` (None: it draws none)."""
    return trajectory_figure(out, job.name) if job.figure else None


def job_spec(job: Job, run_dir: Path) -> TrialSpec:
    """The trial ``job`` runs into ``run_dir``."""
    return TrialSpec(
        run_dir=run_dir,
        controller=job.controller,
        overrides=job.overrides,
        labels=job.labels,
        composition=job.composition,
    )
