"""Many trials, each its own node graph on its own ROS domain (no rclpy import).

Trials run ``jobs`` at a time on this machine (threads that each watch one graph of
processes, or, for composed trials, that each keep one long-lived worker process running
trial after trial: ``launch.composed_worker``), or on a Dask distributed cluster
(``scheduler=ADDRESS``): each worker runs its trial's graph locally into a temporary
directory and returns the run directory's files, which are written here. A trial whose
run directory holds ``outcome.yaml`` with status finished is complete and is not run
again (resumable). Each outcome also holds its bag check (done once, as the trial ends),
the wall time of its phases (``phases_s``: the campaign's breakdown) and the trial's
summary row, made where it ran (``launch.live_summary``). One campaign at a time holds an
output directory (``hold_out_dir``): a second one into it is refused before it writes.
"""

from __future__ import annotations

import fcntl
import hashlib
import itertools
import os
import shutil
import socket
import sys
import tempfile
import threading
import time
from collections.abc import Callable, Iterable
from concurrent.futures import FIRST_COMPLETED, ThreadPoolExecutor, wait
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path

import yaml

from hopper_sim.body.robot_params import DEFAULT_ROBOT_YAML
from hopper_sim.common.contract import COMPOSED_PROCESS, Composition, ExitCode, Outcome, Status
from hopper_sim.common.seeds import trial_seed
from hopper_sim.launch.graph import log_path, log_tail
from hopper_sim.launch.trial_runner import (
    TIMING_FILE,
    TrialGraph,
    TrialSpec,
    composed_args,
    node_params,
    prepare_run,
    share_sim_values,
)
from hopper_sim.launch.worker_client import (
    STOP_TIMEOUT_S,
    WORKER_LOGS,
    ComposedWorker,
    WorkerGone,
    WorkerSlots,
)

OUTCOME_FILE = "outcome.yaml"
# The output directory's lock (its holder's pid inside): kept after the campaign, since
# removing it would let a third campaign lock a new file while a second holds the old one.
LOCK_FILE = ".campaign.lock"


class Stopped(Exception):
    """The campaign was asked to stop (Ctrl-C / SIGTERM): running graphs are stopped."""


class Busy(Exception):
    """Another campaign holds the output directory."""


_held: dict[Path, int] = {}  # output directories this process holds -> how many holds
_held_lock = threading.Lock()


@contextmanager
def hold_out_dir(out: Path):
    """Hold ``out`` for one campaign: an exclusive ``flock`` on ``out/.campaign.lock``,
    which the OS releases when the holder ends, even by SIGKILL (a killed campaign's rerun
    resumes). Raises ``Busy`` at once, having written nothing, while another process holds
    it (the lock file then exists, so opening it creates nothing). Re-entrant within a
    process (run_demo holds it over the campaign and its analysis, ``run_campaign`` too)."""
    key = out.resolve()
    with _held_lock:
        if key in _held:
            _held[key] += 1
            fd = None
        else:
            fd = _lock(out)
            _held[key] = 1
    try:
        yield
    finally:
        with _held_lock:
            _held[key] -= 1
            if not _held[key]:
                del _held[key]
                if fd is not None:
                    os.close(fd)  # releases the flock


def _lock(out: Path) -> int:
    """The locked descriptor of ``out``'s lock file (not inherited by the graphs' nodes)."""
    if (out / LOCK_FILE).exists():
        fd = os.open(out / LOCK_FILE, os.O_RDWR)
    else:
        out.mkdir(parents=True, exist_ok=True)
        fd = os.open(out / LOCK_FILE, os.O_RDWR | os.O_CREAT, 0o644)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        holder = os.pread(fd, 32, 0).decode(errors="replace").strip() or "unknown"
        os.close(fd)
        raise Busy(
            f"{out} is held by another campaign (pid {holder}): wait for it to end or "
            "choose another --out"
        ) from None
    except BaseException:
        os.close(fd)
        raise
    os.ftruncate(fd, 0)
    os.pwrite(fd, f"{os.getpid()}\n".encode(), 0)
    return fd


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
    try:
        outcome = yaml.safe_load((run_dir / OUTCOME_FILE).read_text())
        if outcome["status"] != Status.FINISHED.value:
            return False
        return job is None or outcome.get("digest") == job_digest(job)
    except (OSError, yaml.YAMLError, KeyError, TypeError):
        return False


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
        from hopper_sim.launch.live_summary import summarise_bag  # its analysis imports

        # checked and summarised here, where the trial ran (a Dask worker, say), as a
        # composed worker does: the analysis at the end then reads no bag of it
        outcome |= summarise_bag(run_dir, figure_path(job, run_dir.parent), phases)
    return _write_outcome(run_dir, outcome, phases, t0)


def figure_path(job: Job, out: Path) -> Path | None:
    """Where ``job``'s Fig. 8 goes in the campaign's ``out`` (None: it draws none)."""
    return out / f"{job.name}_trajectory.png" if job.figure else None


def job_spec(job: Job, run_dir: Path) -> TrialSpec:
    return TrialSpec(
        run_dir=run_dir,
        controller=job.controller,
        overrides=job.overrides,
        labels=job.labels,
        composition=job.composition,
    )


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
        timing = yaml.safe_load((run_dir / "logs" / TIMING_FILE).read_text())
        settle, loop = float(timing["settle_wall_s"]), float(timing["trial_wall_s"])
    except (OSError, yaml.YAMLError, KeyError, TypeError, ValueError):
        return {"startup_s": graph_s}
    return {"startup_s": graph_s - settle - loop, "settle_s": settle, "trial_loop_s": loop}


# A trial (its graph's processes, or a worker's reply) is waited for at most its graph's
# start-up time, its settle and sim time at this real-time factor and the close and
# check after it: a hung trial fails alone, stopped by pid, where it held its campaign
# for ever. Why this low: composed trials ran at 6-22x real time here (the slowest day's
# 6x), as three processes at 7-9x, under callgrind's instrumentation at 0.13-0.4x; the
# deadline is for a trial that stopped, never for a slow one.
TRIAL_MIN_RTF = 0.05
AFTER_TRIAL_S = 120.0  # its close, the bag check, the summary and Fig. 8 (~1 s here)


class TrialLate(Exception):
    """A trial did not end by its deadline (``trial_deadline_s``)."""


def trial_deadline_s(job: Job) -> float:
    """How long ``job``'s trial is waited for (s)."""
    sim = node_params("sim", job.overrides.get("sim"))
    before = sim["startup_timeout_s"] + (sim["gravity_ramp_s"] + sim["settle_s"]) / TRIAL_MIN_RTF
    return before + sim["duration_s"] / TRIAL_MIN_RTF + STOP_TIMEOUT_S + AFTER_TRIAL_S


def run_job_in_worker(
    job: Job, run_dir: Path, slots: WorkerSlots, stop: threading.Event, figure: Path | None
) -> dict:
    """``run_job`` for a composed job, in this thread's long-lived worker
    (``launch.composed_worker``): its run directory and parameter files made here, the
    trial run, its bag checked and its summary read there (``live_summary``)."""
    t0, started = time.monotonic(), time.time()
    if run_dir.exists():
        shutil.rmtree(run_dir)  # an incomplete earlier attempt
    spec = job_spec(job, run_dir)
    files = prepare_run(spec)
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
    try:
        reply = worker.run(request, poll, trial_deadline_s(job))
    except Stopped:
        slots.discard(worker)  # mid-trial: stopped by pid, its bag closed
        raise
    except WorkerGone as gone:
        slots.discard(worker)  # died, or hung past its deadline: stopped by pid
        reply = {"code": gone.code, "stopped": False, "phases": {}, "gone": str(gone)}
    if reply.get("exiting"):  # a signal reached the worker alone: it is on its way out
        slots.discard(worker)
    phases = dict(reply["phases"])
    if fresh:
        phases["worker_start_s"] = worker.start_s
    outcome = worker_outcome(job, reply, started, worker)
    if outcome["status"] == Status.FAILED.value:
        gone = reply.get("gone")
        log = f"{gone}\n{worker.log_tail(10)}" if gone else _log_tail(run_dir, 10)
        outcome["log_tail"] = log
    return _write_outcome(run_dir, outcome, phases, t0)


def _log_tail(run_dir: Path, lines: int) -> str:
    """The last lines of a composed trial's log in its run directory."""
    return log_tail(log_path(run_dir / "logs", COMPOSED_PROCESS), lines)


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


def _run_remote(job: Job) -> dict:
    """On a Dask worker: run locally, return the run directory's files as bytes."""
    with tempfile.TemporaryDirectory(prefix="hopper-trial-") as tmp:
        run_dir = Path(tmp) / job.name
        outcome = run_job(job, run_dir)
        files = {
            str(p.relative_to(run_dir)): p.read_bytes() for p in run_dir.rglob("*") if p.is_file()
        }
        figure = figure_path(job, Path(tmp))  # drawn there, beside the run directory
        drawn = figure.read_bytes() if figure is not None and figure.is_file() else None
    return {"outcome": outcome, "files": files, "figure": drawn}


def run_campaign(
    jobs: Iterable[Job],
    out: Path,
    n_jobs: int = 2,
    scheduler: str | None = None,
    on_done: Callable[[dict], None] | None = None,
    stop: threading.Event | None = None,
    workers: bool = True,
) -> list[dict]:
    """Run the incomplete ``jobs`` into ``out/<job.name>``; return every job's outcome.
    Here (no ``scheduler``), composed jobs run in long-lived workers, one a thread
    (``run_job_in_worker``); ``workers=False``: each in a process of its own, as
    processes' jobs do (``run_job``; the tests' reference).

    Setting ``stop`` (from a signal handler, say) stops the running graphs, drops the
    queued jobs and raises ``Stopped``. The caller's handler should only set it: an
    exception raised by a handler inside the futures' lock handling (KeyboardInterrupt)
    can leave a future's lock held, and the pool then never finishes (seen here under
    load: Ctrl-C hung a campaign). Raises ``Busy`` while another campaign holds ``out``."""
    with hold_out_dir(out):
        return _run_campaign(list(jobs), out, n_jobs, scheduler, on_done, stop, workers)


def _run_campaign(jobs, out, n_jobs, scheduler, on_done, stop, workers) -> list[dict]:
    todo = [j for j in jobs if not is_complete(out / j.name, j)]
    done = [
        yaml.safe_load((out / j.name / OUTCOME_FILE).read_text()) for j in jobs if j not in todo
    ]
    for o in done:
        if on_done:
            on_done(o | {"skipped": True})
    if scheduler:
        done += _run_dask(todo, out, scheduler, on_done)
        return done
    stop = stop if stop is not None else threading.Event()
    pool = ThreadPoolExecutor(max_workers=max(1, n_jobs))
    slots = WorkerSlots(out / WORKER_LOGS)

    def run(job: Job) -> dict:
        if not workers or job.composition is not Composition.COMPOSED:
            return run_job(job, out / job.name, stop)
        return run_job_in_worker(job, out / job.name, slots, stop, figure_path(job, out))

    try:
        pending = {pool.submit(run, j) for j in todo}
        while pending and not stop.is_set():
            finished, pending = wait(pending, timeout=0.2, return_when=FIRST_COMPLETED)
            for f in finished:
                if isinstance(f.exception(), Stopped):
                    continue
                o = f.result()
                done.append(o)
                if on_done:
                    on_done(o)
    except BaseException:
        stop.set()
        raise
    finally:
        # Stopped or failed: the running graphs see ``stop`` and end; queued jobs go.
        pool.shutdown(wait=True, cancel_futures=True)
        slots.stop()  # every worker started, by pid
    if stop.is_set() and pending:
        raise Stopped(f"{len(pending)} job(s) not finished")
    return done


def _run_dask(jobs: list[Job], out: Path, scheduler: str, on_done) -> list[dict]:
    from distributed import Client
    from distributed import as_completed as dask_completed

    results = []
    with Client(scheduler) as client:
        futures = client.map(_run_remote, jobs, key=[f"hopper-{j.name}" for j in jobs], pure=False)
        for fut in dask_completed(futures):
            res = fut.result()
            run_dir = out / res["outcome"]["name"]
            if run_dir.exists():
                shutil.rmtree(run_dir)
            for rel, data in res["files"].items():
                path = run_dir / rel
                path.parent.mkdir(parents=True, exist_ok=True)
                path.write_bytes(data)
            if res.get("figure") is not None:
                (out / f"{res['outcome']['name']}_trajectory.png").write_bytes(res["figure"])
            results.append(res["outcome"])
            if on_done:
                on_done(res["outcome"])
    return results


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
    jobs = []
    for w in omegas:
        overrides = {role: dict(v) for role, v in (extra or {}).items()}
        overrides.setdefault("constant", {}).update(omega_rad_s=float(w))
        overrides.setdefault("sim", {}).update(duration_s=float(duration_s))
        jobs.append(Job(f"omega{w:06.2f}", "constant", overrides, {}))
    return jobs
