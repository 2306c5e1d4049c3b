"""Running one campaign trial (no rclpy): as a graph of processes (``run_job``) or in
this thread's long-lived composed worker (``run_job_in_worker``), each waited for at
most its deadline (``trial_deadline_s``) and recorded in its run directory's
``outcome.yaml``: its status, exit codes, digest, where and when it ran, its bag check,
the wall time of its phases (``phases_s``) and its summary row, made where it ran
(``launch.live_summary``)."""

from __future__ import annotations

import os
import shutil
import socket
import sys
import threading
import time
from pathlib import Path

import yaml

from hopper_sim.common.contract import COMPOSED_PROCESS, ExitCode, Outcome, Status
from hopper_sim.common.run_layout import OUTCOME_FILE, logs_dir, sim_timing_path
from hopper_sim.launch.graph import log_path, log_tail
from hopper_sim.launch.jobs import Job, figure_path, job_digest, job_spec
from hopper_sim.launch.trial_runner import TrialGraph, composed_args, node_params, prepare_run
from hopper_sim.launch.worker_client import (
    STOP_TIMEOUT_S,
    ComposedWorker,
    WorkerGone,
    WorkerSlots,
)

# A trial (its graph's processes, or a worker's reply) is waited for at most its graph's
# start-up time, its settle and sim time at this real-time factor and the close and
# check after it: a hung trial fails alone, stopped by pid, where it held its campaign
# for ever. Why this low: composed trials ran at 6-22x real time here (the slowest day's
# 6x), as three processes at 7-9x, under callgrind's instrumentation at 0.13-0.4x; the
# deadline is for a trial that stopped, never for a slow one.
TRIAL_MIN_RTF = 0.05
AFTER_TRIAL_S = 120.0  # its close, the bag check, the summary and Fig. 8 (~1 s here)


class Stopped(Exception):
    """The campaign was asked to stop (Ctrl-C / SIGTERM): running graphs are stopped."""


class TrialLate(Exception):
    """A trial did not end by its deadline (``trial_deadline_s``)."""


def trial_deadline_s(job: Job) -> float:
    """How long ``job``'s trial is waited for (s)."""
    sim = node_params("sim", job.overrides.get("sim"))
    before = sim["startup_timeout_s"] + (sim["gravity_ramp_s"] + sim["settle_s"]) / TRIAL_MIN_RTF
    return before + sim["duration_s"] / TRIAL_MIN_RTF + STOP_TIMEOUT_S + AFTER_TRIAL_S


def run_job(job: Job, run_dir: Path, stop: threading.Event | None = None) -> dict:
    """Run one trial's graph to its end into ``run_dir``; never raises for a failed node.
    Setting ``stop`` ends the graph early (raises ``Stopped``; no outcome is written)."""
    t0, started = time.monotonic(), time.time()
    if run_dir.exists():
        shutil.rmtree(run_dir)  # an incomplete earlier attempt
    trial = TrialGraph(job_spec(job, run_dir))
    limit_s = trial_deadline_s(job)
    deadline = time.monotonic() + limit_s

    def poll():
        if stop is not None and stop.is_set():
            raise Stopped(job.name)
        if time.monotonic() > deadline:
            raise TrialLate(f"{job.name} did not end within {limit_s:g} s")

    t1, late = time.monotonic(), ""
    try:
        trial.start()
        result = trial.wait(poll)
    except TrialLate as e:  # its graph is stopped by pid below, the trial failed
        result, late = Outcome(Status.FAILED, trial.clock_process), f"{e}\n"
    finally:
        codes = trial.stop()
    phases = graph_phases(run_dir, time.monotonic() - t1)
    outcome = _outcome(job, result, codes, started)
    if result.status is Status.FAILED:
        node = next(n for n in trial.graph.nodes if n.name == result.node)
        outcome["log_tail"] = late + node.log_tail(10)
    elif trial.spec.record:
        from hopper_sim.launch.live_summary import summarise_read_back  # its analysis imports

        # checked and summarised here, where the trial ran (a Dask worker, say), as a
        # composed worker does: the analysis at the end then reads no bag of it
        outcome |= summarise_read_back(run_dir, figure_path(job, run_dir.parent), phases)
    return _write_outcome(run_dir, outcome, phases, t0)


def _outcome(job: Job, result: Outcome, codes: dict, started: float) -> dict:
    return {
        "name": job.name,
        "status": result.status.value,
        "failed_node": result.node,
        "exit_codes": codes,
        "labels": job.labels,
        "composition": job.composition.value,
        "digest": job_digest(job),
        # where and when it ran (wall clock, s since the epoch): a campaign's record
        "ran_on": {"host": socket.gethostname(), "pid": os.getpid(), "worker": _worker()},
        "wall_start_s": started,
    }


def _write_outcome(run_dir: Path, outcome: dict, phases: dict, t0: float) -> dict:
    """``outcome`` with its end and its phases (wall s; ``campaign_s``: the rest of the
    trial's time here since ``t0``, the campaign's own bookkeeping) into ``run_dir``."""
    phases["campaign_s"] = time.monotonic() - t0 - sum(phases.values())
    outcome["wall_end_s"] = time.time()
    outcome["phases_s"] = phases
    (run_dir / OUTCOME_FILE).write_text(yaml.safe_dump(outcome, sort_keys=False))
    return outcome


def graph_phases(run_dir: Path, graph_s: float) -> dict[str, float]:
    """A trial graph's phases from outside: its settle and trial loop (the simulator's
    timing report), and the rest of the graph's time (its processes' start, discovery,
    close) as ``startup_s``."""
    try:
        timing = yaml.safe_load(sim_timing_path(run_dir).read_text())
        settle, loop = float(timing["settle_wall_s"]), float(timing["trial_wall_s"])
    except (OSError, yaml.YAMLError, KeyError, TypeError, ValueError):
        return {"startup_s": graph_s}
    return {"startup_s": graph_s - settle - loop, "settle_s": settle, "trial_loop_s": loop}


def run_job_in_worker(
    job: Job, run_dir: Path, slots: WorkerSlots, stop: threading.Event, figure: Path | None
) -> dict:
    """``run_job`` for a composed job, in this thread's long-lived worker
    (``launch.composed_worker``): its run directory and parameter files made here, the
    trial run, its bag checked and its summary read there (``live_summary``)."""
    t0, started = time.monotonic(), time.time()
    if run_dir.exists():
        shutil.rmtree(run_dir)  # an incomplete earlier attempt
    files = prepare_run(job_spec(job, run_dir))
    request = {"argv": composed_args(files), "run_dir": str(run_dir),
               "figure": str(figure) if figure else None}  # fmt: skip

    def poll():
        if stop.is_set():
            raise Stopped(job.name)

    fresh = slots.current() is None
    try:
        worker = slots.worker(poll)
    except WorkerGone as gone:  # it did not start (stopped by pid): this trial fails alone
        result = Outcome(Status.FAILED, COMPOSED_PROCESS)
        outcome = _outcome(job, result, {COMPOSED_PROCESS: gone.code}, started)
        outcome["log_tail"] = str(gone)
        return _write_outcome(run_dir, outcome, {}, t0)
    reply = _worker_reply(worker, slots, request, poll, trial_deadline_s(job))
    phases = dict(reply["phases"])
    if fresh:
        phases["worker_start_s"] = worker.start_s
    outcome = worker_outcome(job, reply, started, worker)
    if outcome["status"] == Status.FAILED.value:
        gone = reply.get("gone")
        log = f"{gone}\n{worker.log_tail(10)}" if gone else _log_tail(run_dir, 10)
        outcome["log_tail"] = log
    return _write_outcome(run_dir, outcome, phases, t0)


def _worker_reply(worker, slots: WorkerSlots, request: dict, poll, deadline_s: float) -> dict:
    """``worker``'s reply to ``request``; a worker stopped, dead, hung or on its way out
    is discarded (stopped by pid), and the thread's next trial starts another."""
    try:
        reply = worker.run(request, poll, deadline_s)
    except Stopped:
        slots.discard(worker)  # mid-trial: stopped by pid, its bag closed
        raise
    except WorkerGone as gone:
        slots.discard(worker)  # died, or hung past its deadline: stopped by pid
        return {"code": gone.code, "stopped": False, "phases": {}, "gone": str(gone)}
    if reply.get("exiting"):  # a signal reached the worker alone: it is on its way out
        slots.discard(worker)
    return reply


def _log_tail(run_dir: Path, lines: int) -> str:
    """The last lines of a composed trial's log in its run directory."""
    return log_tail(log_path(logs_dir(run_dir), COMPOSED_PROCESS), lines)


def worker_outcome(job: Job, reply: dict, started: float, worker: ComposedWorker) -> dict:
    """The outcome of a worker's reply: finished (exit 0), failed (the trial's exit
    code, or the worker gone), or interrupted (a stop signal reached the worker alone:
    not complete, run again at the rerun)."""
    code = reply["code"]
    if reply["stopped"]:
        result = Outcome(Status.INTERRUPTED)
    elif code == ExitCode.OK:
        result = Outcome(Status.FINISHED)
    else:
        result = Outcome(Status.FAILED, COMPOSED_PROCESS)
    outcome = _outcome(job, result, {COMPOSED_PROCESS: code}, started)
    # the worker that ran it, and the trial's own domain there
    outcome["ran_on"] |= {"process": worker.pid, "domain_id": reply.get("domain_id")}
    for key in ("bag_check", "bag_check_detail", "summary", "summary_version", "custom"):
        if key in reply:
            outcome[key] = reply[key]
    return outcome


def _worker() -> str:
    """The Dask worker's address when run by one, else "local"."""
    if "distributed" not in sys.modules:  # not a Dask worker; importing it costs ~1 s
        return "local"
    try:
        from distributed import get_worker

        return get_worker().address
    except (ImportError, ValueError):
        return "local"
