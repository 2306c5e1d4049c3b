"""Run the hopper node graph (run_demo.py, hopper-demo): one recorded trial, or a campaign
of them, as the options of ``launch.demo_options`` say (their table is that module's
docstring, printed by --help)."""

from __future__ import annotations

import os
import signal
import sys
import threading
import time
from contextlib import ExitStack
from datetime import datetime
from pathlib import Path

from hopper_sim.common import contract
from hopper_sim.common.contract import ExitCode, Outcome, Status
from hopper_sim.common.param_spec import ParameterError
from hopper_sim.common.run_layout import CAMPAIGN_TIMING_FILE
from hopper_sim.launch.demo_options import PROG, overrides_from, parse_args
from hopper_sim.launch.experiments import TRIAL

REPO = contract.REPO_ROOT


def summarize_bag(run_dir: Path):
    """The trial's numbers from its bag (the offline analysis), its figure beside it, and
    the bag check (recorded against published counts); returns the check's ``Verdict``."""
    from hopper_sim.analysis.figures import fig_trial
    from hopper_sim.analysis.trials import load_trial, summary_row
    from hopper_sim.recording.bag import check

    trial = load_trial(run_dir)
    r = summary_row(trial)
    unstable = f"yes at {r['unstable_time_s']:.2f} s" if r["unstable"] else "no"
    print(f"  bag {run_dir}: {trial.report.describe()}")
    print(
        f"  readings {trial.metrics.readings}, mean distance {r['mean_distance_m']:.3f} m, "
        f"min distance {r['min_distance_m']:.3f} m, final distance "
        f"{r['final_distance_m']:.3f} m, attractor switches {r['switches']}, "
        f"unstable {unstable}"
    )
    fig = run_dir / "trajectory.png"
    fig_trial(trial, fig)
    print(f"  figure {fig}")
    result = check(run_dir)
    off = {t: got - n for t, (n, got) in result.rows.items() if got != n}
    print(f"  bag check: {result}" + (f" (recorded - published: {off})" if off else ""))
    return result.verdict


def print_foxglove(spec) -> None:
    """Where the live view is, and a warning when it is open beyond this machine."""
    from hopper_sim.launch.trial_runner import node_params
    from hopper_sim.viewing.foxglove_relay import LOCAL_HOSTS

    p = node_params("foxglove", spec.overrides.get("foxglove"))
    port = p["port"] or "<any free port: see logs/foxglove.log>"
    layout = REPO / "docs" / "foxglove_layout.json"
    print(
        f"hopper: live view at ws://{p['host']}:{port} (Foxglove app: Open connection; "
        f"layout {layout}); the trial starts once the bridge relays it",
        flush=True,
    )
    if p["host"] not in LOCAL_HOSTS:
        print(
            f"{PROG}: warning: the Foxglove server listens on {p['host']}: anyone who reaches "
            "it sees the whole graph (no authentication)",
            file=sys.stderr,
            flush=True,
        )


def render_video(run_dir: Path, out: Path, quiet: bool) -> None:
    """The trial's video from its bag (``hopper-render``); a relative ``out`` goes into
    the run directory."""
    from hopper_sim.viewing.video import VideoOptions, render_bag

    path = out if out.is_absolute() else run_dir / out
    frames = render_bag(run_dir, VideoOptions(out=path), progress=not quiet)
    print(f"  video {path} ({frames} frames)")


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

    from hopper_sim.recording.bag import Verdict, check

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


def chosen_domain(args) -> tuple[int | None, str]:
    """The trial's ROS domain and where it comes from: ``--domain-id``, else the shell's
    ``ROS_DOMAIN_ID`` (as every ROS 2 tool honours it), else None: a leased one."""
    from hopper_sim.launch.graph import USER_DOMAIN_IDS

    if args.domain_id is not None:
        return args.domain_id, "--domain-id"
    text = os.environ.get("ROS_DOMAIN_ID", "").strip()
    if not text:
        return None, "leased for this run"
    if not (text.isdigit() and int(text) in USER_DOMAIN_IDS):
        raise ParameterError(f"ROS_DOMAIN_ID={text!r} in the environment: must be 0-232")
    return int(text), "from the shell's ROS_DOMAIN_ID"


def build_trial(args):
    """The trial's spec and graph, every parameter checked; nothing started yet."""
    from hopper_sim.launch.trial_runner import TrialGraph, TrialSpec, wait_for_subscriber

    # Into the current directory, as ros2 bag record writes (``make demo``: the repo's).
    stamp = datetime.now().strftime("trial_%Y%m%d_%H%M%S")
    run_dir = (args.bag or Path("bags") / stamp).absolute()
    overrides = overrides_from(args)  # also the controller the files set
    domain_id, domain_from = chosen_domain(args)
    spec = TrialSpec(
        run_dir=run_dir,
        controller=args.controller,
        record=not args.no_record,
        foxglove=args.foxglove is not None,
        overrides=overrides,
        composition=args.composition,
        discovery=args.discovery,
    )
    # The demo's progress monitor must see the trial from its first reading.
    sim = spec.overrides["sim"]
    wait_for_subscriber(sim, contract.MONITOR_NODE, [contract.GOAL_DISTANCE])
    return spec, TrialGraph(spec, domain_id), domain_from


def run_trial(args, trial, monitor) -> tuple[Outcome, dict[str, int]]:
    """Start the graph, print a progress line a second, stop it: outcome, exit codes."""
    stopping = {"signal": None}

    def on_signal(signum, _frame):
        stopping["signal"] = signum

    for sig in contract.STOP_SIGNALS:
        signal.signal(sig, on_signal)
    last = [0.0]

    def poll():
        if stopping["signal"] is not None:
            raise KeyboardInterrupt
        if not args.quiet and time.monotonic() - last[0] > 1.0:
            last[0] = time.monotonic()
            print("  " + monitor.line(), flush=True)

    outcome = Outcome(Status.INTERRUPTED)
    try:
        trial.start()
        outcome = trial.wait(poll)
    except KeyboardInterrupt:
        outcome = Outcome(Status.INTERRUPTED)
    finally:
        codes = trial.stop()
        monitor.close()
    return outcome, codes


def main(argv=None) -> int:
    args = parse_args(argv)
    if args.experiment != TRIAL:
        return run_experiment(args)
    from hopper_sim.launch.graph import DomainTaken

    try:
        spec, trial, domain_from = build_trial(args)
    except (ParameterError, OSError, DomainTaken) as e:
        print(f"{PROG}: {e}", file=sys.stderr)
        return ExitCode.USAGE
    print(
        f"hopper: run directory {spec.run_dir} (ROS_DOMAIN_ID={trial.domain_id}, "
        f"{domain_from}; discovery {args.discovery})",
        flush=True,
    )
    # This process's monitor discovers as the graph's nodes do.
    for name in ("ROS_AUTOMATIC_DISCOVERY_RANGE", "ROS_STATIC_PEERS"):
        if name in trial.graph.env:
            os.environ[name] = trial.graph.env[name]
        else:
            os.environ.pop(name, None)
    from hopper_sim.launch.monitor import TrialMonitor

    try:
        monitor = TrialMonitor(trial.domain_id)
    except BaseException:
        trial.stop()  # nothing started: the domain's lease let go
        raise
    if spec.foxglove:
        print_foxglove(spec)
    if args.controller == "none":
        print(outside_controller_hint(trial), flush=True)
    return finish_trial(args, spec, trial, monitor)


def outside_controller_hint(trial) -> str:
    """What to run where for ``--controller none``: the environment and the command."""
    from hopper_sim.launch.graph import Discovery

    env = trial.graph.env
    where = "on the controller's machine (a checkout with its .venv)"
    names = ["ROS_DOMAIN_ID", "ROS_AUTOMATIC_DISCOVERY_RANGE"]
    if trial.graph.discovery is Discovery.LOCALHOST:
        where = "in another shell on this machine"
    elif env.get("ROS_STATIC_PEERS"):
        names.append("ROS_STATIC_PEERS")
    exports = " ".join(f"{n}={env[n]}" for n in names)
    peers = (
        ""
        if trial.graph.discovery is Discovery.LOCALHOST
        else "\n  (no multicast between the machines: add ROS_STATIC_PEERS=<this machine's "
        f"address> there; open UDP {ports(trial.domain_id)} both ways, docs/contract.md)"
    )
    return (
        f"hopper: no controller started; the simulator waits for a publisher of "
        f"{contract.ROTOR_COMMAND}. Run {where}:\n  {exports} "
        f"{sys.executable} {REPO / 'hopper_asm' / 'examples' / 'outside_controller.py'}" + peers
    )


def ports(domain_id: int) -> str:
    """The UDP ports of a domain's RTPS traffic (the well-known ports: discovery and user
    multicast, then each participant's unicast pair, 2 apart)."""
    base = 7400 + 250 * domain_id
    return f"{base}-{base + 1} (multicast) and {base + 10}-{base + 11} + 2 per participant"


def finish_trial(args, spec, trial, monitor) -> int:
    """Run the built trial to its end and report it: the exit code."""
    outcome, codes = run_trial(args, trial, monitor)
    if outcome.status is Status.FAILED:
        node = next(n for n in trial.graph.nodes if n.name == outcome.node)
        print(
            f"{PROG}: node '{outcome.node}' failed (exit {node.returncode()}); last log lines:\n"
            f"{node.log_tail(5)}",
            file=sys.stderr,
        )
        return ExitCode.FAILURE
    st = monitor.status
    print(f"hopper: {outcome}" + (f": {st.reason}" if st and st.reason else ""))
    if st is not None:
        print(
            f"  commands applied {st.commands_applied}; rejected: non-finite "
            f"{st.rejected_non_finite}, out of range {st.rejected_out_of_range}, stale "
            f"{st.rejected_stale}, from another controller {st.rejected_foreign}"
        )
    failed = False  # the bag checked and not ok (lost, extra, its clock, its metadata)
    if spec.record:
        failed = summarize_bag(spec.run_dir).failed
        if args.video:
            render_video(spec.run_dir, args.video, args.quiet)
    else:
        m = monitor.metrics
        print(
            f"  readings {m.readings}, mean distance {m.mean_distance_m:.3f} m, "
            f"min distance {m.min_distance_m:.3f} m, final distance {m.distance_m:.3f} m"
        )
    print(f"  logs and parameters in {spec.run_dir}; exit codes {codes}")
    if outcome.status is Status.INTERRUPTED:  # Ctrl-C / SIGTERM: 130 from every command
        return ExitCode.INTERRUPTED
    return ExitCode.FAILURE if failed else ExitCode.OK


if __name__ == "__main__":  # python -m hopper_sim.launch.demo: what run_demo.py runs
    sys.exit(main())
