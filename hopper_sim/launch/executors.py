"""Where a campaign's trials run (no rclpy): ``jobs`` at a time on this machine (threads
that each watch one graph of processes, or, for composed trials, that each keep one
long-lived worker process running trial after trial: ``launch.composed_worker``), or on
a Dask distributed cluster (``scheduler=ADDRESS``): each Dask worker runs its trial's
graph locally into a temporary directory and returns the run directory's files, which
are written here. A trial whose run directory holds a finished ``outcome.yaml`` of its
digest is not run again (resumable)."""

from __future__ import annotations

import shutil
import tempfile
import threading
from collections.abc import Callable, Iterable
from concurrent.futures import FIRST_COMPLETED, ThreadPoolExecutor, wait
from pathlib import Path

import yaml

from hopper_sim.common.contract import Composition
from hopper_sim.common.run_layout import OUTCOME_FILE, trajectory_figure
from hopper_sim.launch.job_run import Stopped, run_job, run_job_in_worker
from hopper_sim.launch.jobs import Job, figure_path, is_complete
from hopper_sim.launch.out_lock import hold_out_dir
from hopper_sim.launch.worker_client import WORKER_LOGS, WorkerSlots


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
        jobs = list(jobs)
        todo = [j for j in jobs if not is_complete(out / j.name, j)]
        done = [yaml.safe_load((out / j.name / OUTCOME_FILE).read_text())
                for j in jobs if j not in todo]  # fmt: skip
        for o in done:
            if on_done:
                on_done(o | {"skipped": True})
        if scheduler:
            return done + run_on_dask(todo, out, scheduler, on_done)
        return done + run_here(todo, out, n_jobs, on_done, stop, workers)


def run_here(jobs: list[Job], out: Path, n_jobs: int, on_done, stop, workers: bool) -> list:
    """``jobs`` on this machine, ``n_jobs`` at a time (``run_campaign``'s)."""
    done = []
    stop = stop if stop is not None else threading.Event()
    pool = ThreadPoolExecutor(max_workers=max(1, n_jobs))
    slots = WorkerSlots(out / WORKER_LOGS)

    def run(job: Job) -> dict:
        if not workers or job.composition is not Composition.COMPOSED:
            return run_job(job, out / job.name, stop)
        return run_job_in_worker(job, out / job.name, slots, stop, figure_path(job, out))

    try:
        pending = {pool.submit(run, j) for j in jobs}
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


def run_on_dask(jobs: list[Job], out: Path, scheduler: str, on_done) -> list[dict]:
    """``jobs`` on the Dask cluster at ``scheduler``, their files written into ``out``."""
    from distributed import Client
    from distributed import as_completed as dask_completed

    results = []
    with Client(scheduler) as client:
        futures = client.map(_run_remote, jobs, key=[f"hopper-{j.name}" for j in jobs], pure=False)
        for fut in dask_completed(futures):
            res = fut.result()
            name = res["outcome"]["name"]
            run_dir = out / name
            if run_dir.exists():
                shutil.rmtree(run_dir)
            for rel, data in res["files"].items():
                path = run_dir / rel
                path.parent.mkdir(parents=True, exist_ok=True)
                path.write_bytes(data)
            if res.get("figure") is not None:
                trajectory_figure(out, name).write_bytes(res["figure"])
            results.append(res["outcome"])
            if on_done:
                on_done(res["outcome"])
    return results
