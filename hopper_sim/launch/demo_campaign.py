"""A campaign of run_demo.py (hopper-demo ``--experiment``): its jobs from the parsed
options, its recorded graphs with a progress bar, then its bag checks and its analysis
(``launch.experiments``), the output directory held by it alone."""

from __future__ import annotations

import signal
import sys
import threading
import time
from contextlib import ExitStack
from pathlib import Path

from hopper_sim.common import contract
from hopper_sim.common.contract import ExitCode, Status
from hopper_sim.common.param_spec import ParameterError
from hopper_sim.common.run_layout import CAMPAIGN_TIMING_FILE
from hopper_sim.launch.demo_options import PROG
from hopper_sim.launch.demo_overrides import overrides_from


def experiment_setting(args):
    """The ``experiments.Setting`` of the command line's values."""
    from hopper_sim.launch.experiments import Setting
    from hopper_sim.nodes.sim_params import sim_params

    duration = args.duration if args.duration is not None else sim_params()["duration_s"]
    return Setting(duration, overrides_from(args), tuple(args.sigmas), args.trials,
                   tuple(args.omegas or ()), dict(args.grid), args.control)  # fmt: skip


def experiment_jobs(args) -> list:
    """The campaign's jobs of ``--experiment`` (ParameterError for a bad value)."""
    from hopper_sim.launch.experiments import experiment_jobs as jobs_of
    from hopper_sim.launch.trial_runner import check_jobs

    jobs = jobs_of(args.experiment, experiment_setting(args))
    for job in jobs:
        job.composition = args.composition
    check_jobs(jobs)
    return jobs


def run_experiment(args) -> int:
    """A campaign of recorded graphs, then its analysis from the bags; ``--out`` held by
    this campaign alone (another one into it: one line, exit 2)."""
    from hopper_sim.launch import campaign

    try:
        jobs = experiment_jobs(args)
    except ParameterError as e:
        print(f"{PROG}: {e}", file=sys.stderr)
        return ExitCode.USAGE
    with ExitStack() as held:
        # Held over the campaign and its analysis, taken before the progress bar or any file.
        try:
            held.enter_context(campaign.hold_out_dir(args.out))
        except campaign.Busy as e:
            print(f"{PROG}: {e}", file=sys.stderr)
            return ExitCode.USAGE
        except OSError as e:
            print(f"{PROG}: --out {args.out}: {e.strerror or e}", file=sys.stderr)
            return ExitCode.USAGE
        return run_held_experiment(args, jobs)


def run_held_experiment(args, jobs) -> int:
    """run_experiment's campaign and report, ``args.out`` held."""
    from tqdm import tqdm

    from hopper_sim.launch import campaign

    bar = tqdm(total=len(jobs), desc=args.experiment, unit="run", disable=args.quiet)
    failed = []
    marks = {"started_at_s": time.monotonic()}
    # on Dask the trials run on its workers, not here: the imports start now
    imports = IdleImports(len(jobs), len(jobs) + 1 if args.dask_scheduler else args.jobs)

    def on_done(outcome):
        if outcome["status"] != Status.FINISHED.value:
            failed.append(outcome)
            tqdm.write(f"{PROG}: {outcome['name']}: {outcome['status']}", file=sys.stderr)
        bar.update(1)
        imports.one_done()

    stop = threading.Event()

    def on_signal(signum, _frame):
        # only set a flag: see campaign.run_campaign on exceptions raised from handlers
        stop.set()

    for sig in contract.STOP_SIGNALS:  # SIGTERM stops the campaign like Ctrl-C
        signal.signal(sig, on_signal)
    try:
        outcomes = campaign.run_campaign(
            jobs, args.out, args.jobs, args.dask_scheduler, on_done, stop
        )
    except (KeyboardInterrupt, campaign.Stopped):
        print(f"{PROG}: interrupted; complete runs are kept, rerun to resume", file=sys.stderr)
        return ExitCode.INTERRUPTED
    finally:
        bar.close()
    marks["trials_done_at_s"] = time.monotonic()
    imports.join()  # the analysis imports nothing a thread is still importing
    finished = [o for o in outcomes if o["status"] == Status.FINISHED.value]
    report_experiment(args, marks["trials_done_at_s"] - marks["started_at_s"], finished)
    bad = report_checks(args.out, finished)
    marks["analysed_at_s"] = time.monotonic()
    write_timing(args.out, marks, args.jobs, len(jobs))
    if failed:
        print(
            f"{PROG}: {len(failed)} run(s) failed: {[f['name'] for f in failed]}", file=sys.stderr
        )
        return ExitCode.FAILURE
    return ExitCode.FAILURE if bad else ExitCode.OK


class IdleImports:
    """The analysis's imports (matplotlib: ~0.5 s of CPU) in a thread, started once fewer
    trials are left than there are workers: a worker is then idle, so its core imports
    them for nothing. Started with the trials, they took that time from a worker's
    trial (two workers on two cores); after the trials, the analysis would wait for them.

    Args:
        trials: the campaign's trials (done ones included: each counts down once).
        workers: the trials run at a time (``--jobs``).
    """

    def __init__(self, trials: int, workers: int):
        self.left, self.workers = trials, workers
        self.lock = threading.Lock()
        self.thread = threading.Thread(target=_import_analysis, daemon=True, name="imports")
        self._start_if_idle()

    def one_done(self) -> None:
        with self.lock:
            self.left -= 1
            self._start_if_idle()

    def _start_if_idle(self) -> None:
        if self.left < self.workers and self.thread.ident is None:  # ident: started
            self.thread.start()

    def join(self) -> None:
        """After the trials: the imports done (started now if no worker was idle)."""
        with self.lock:
            if self.thread.ident is None:
                self.thread.start()
        self.thread.join()


def _import_analysis() -> None:
    from hopper_sim.analysis import campaign_analysis  # noqa: F401 - its modules, loaded
    from hopper_sim.analysis.figures import preload

    preload()


def write_timing(out: Path, marks: dict, jobs: int, trials: int) -> None:
    """The campaign's marks (``time.monotonic``, s: the one clock of this host, so a
    bench that started this process compares them with its own) into ``out``."""
    import yaml

    record = {"jobs": jobs, "trials": trials, **marks}
    (out / CAMPAIGN_TIMING_FILE).write_text(yaml.safe_dump(record, sort_keys=False))


def report_checks(out: Path, outcomes: list[dict]) -> list[str]:
    """One line of the bag checks, done as each trial ended (a run finished before
    they were is checked now); the runs whose check failed, each named on stderr."""
    from collections import Counter

    from hopper_sim.recording.bag_check import Verdict, check

    verdicts, bad = Counter(), []
    for o in outcomes:
        v = Verdict(o["bag_check"]) if "bag_check" in o else check(out / o["name"]).verdict
        verdicts[v.value] += 1
        if v.failed:
            bad.append(o["name"])
            detail = o.get("bag_check_detail", v.value)
            print(f"{PROG}: {o['name']}: bag check: {detail}", file=sys.stderr)
    if verdicts:
        print("  bag check: " + ", ".join(f"{n} {k}" for k, n in sorted(verdicts.items())))
    return bad


def report_experiment(args, wall_s: float, outcomes: list[dict] = ()) -> None:
    """Analyse the campaign's bags and say where the tables and figures are; a run its
    worker summarised as it ended (``outcome["summary"]``) is not read again."""
    from hopper_sim.analysis.trials import stored_summary
    from hopper_sim.launch.experiments import EXPERIMENTS

    usable = {o["name"]: stored_summary(o) for o in outcomes}
    known = {args.out / o["name"]: o for o in outcomes if usable[o["name"]] is not None}
    experiment, setting = EXPERIMENTS[args.experiment], experiment_setting(args)
    result = experiment.analyse(args.out, setting, known)
    print(f"hopper: {experiment.said(args.out, setting, result, wall_s)}")
