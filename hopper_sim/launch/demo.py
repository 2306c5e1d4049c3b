"""Run the hopper node graph (run_demo.py, hopper-demo): by default one trial of the
paper's setting (the node YAMLs' values, the last line here), ASM controller, one process
per node.

Experiments (each run its own recorded graph on its own ROS domain):
  --experiment characterize --omegas 0:60:2.5 --duration 10 --out DIR    (Sec. 3.2, Figs. 4-6)
  --experiment noise-sweep [--sigmas S1,S2,...] --trials 20 --duration 250 --out DIR
                                                                       (Sec. 4, Figs. 8-10)
  --experiment grid --sigmas 100,150 --grid k=0.5,1,2 [--grid NAME=...] --trials 5 --out DIR
                                           (the sweep at every ASM setting; the best one)
add --jobs N (graphs at a time, default: cores) or --dask-scheduler ADDRESS.
--attractors auto places the ASM attractors from a characterization.csv (--characterization).
--activity bearing makes A(t) the goal's bearing from the heading (Sec. 5's future work).
--streams lean publishes only what the analysis needs (no viewer topics; bags ~8x smaller).
--composition composed runs a trial's nodes in one process (the same messages, 1.4-2.3x
faster; the default of the experiments), processes one process per node (of a trial)."""

from __future__ import annotations

import argparse
import os
import signal
import sys
import threading
import time
from contextlib import ExitStack
from datetime import datetime
from pathlib import Path

from hopper_asm.activity import Activity
from hopper_sim.analysis.goal_score import SIGMAS
from hopper_sim.common import contract
from hopper_sim.common.cli import (
    OneLineParser,
    finite_float,
    float_list,
    grid_entry,
    int_in,
    number_grid,
    yaml_default,
)
from hopper_sim.common.contract import Composition, ExitCode, Outcome, Status
from hopper_sim.common.param_spec import ParameterError, values
from hopper_sim.launch.overrides import LEAN_STREAMS, ROLES, Streams, read_overrides

REPO = contract.REPO_ROOT
PROG = "run_demo"


def parse_args(argv=None) -> argparse.Namespace:
    ap = OneLineParser(
        prog=PROG,
        description=__doc__ + "\n" + defaults_line(),
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    add_trial_options(ap)
    add_recording_options(ap)
    add_viewing_options(ap)
    add_experiment_options(ap)
    args = ap.parse_args(argv)
    args.streams = Streams(args.streams)
    default = Composition.PROCESSES if args.experiment == "trial" else Composition.COMPOSED
    args.composition = Composition(args.composition) if args.composition else default
    check_args(ap, args)
    return args


def defaults_line() -> str:
    """The trial the defaults run, from the node YAMLs (so the help cannot disagree)."""
    from hopper_sim.launch.trial_runner import node_params

    sim, asm = node_params("sim"), node_params("asm")
    return (
        f"defaults: goal ({sim['goal_x_m']:g}, {sim['goal_y_m']:g}), sigma = {asm['sigma']:g}, "
        f"{sim['duration_s']:g} s sim time, {sim['mode']} (sim_node.yaml, asm_node.yaml)"
    )


def _group(ap: argparse.ArgumentParser, title: str, adder) -> argparse._ArgumentGroup:
    """The option group ``title``, described by its adder's docstring."""
    return ap.add_argument_group(title, adder.__doc__)


def _from_yaml(g, flag: str, kind, what: str, role: str, key: str) -> None:
    """``flag`` overriding ``role``'s YAML ``key``; the help shows the YAML's default."""
    g.add_argument(flag, type=kind, help=f"{what} (default: {yaml_default(role, key)})")


def add_trial_options(ap: argparse.ArgumentParser) -> None:
    """What one trial runs: the controller, its noise, the goal, the clock."""
    g = _group(ap, "trial", add_trial_options)
    _from_yaml(g, "--sigma", finite_float, "ASM noise std", "asm", "sigma")
    _from_yaml(g, "--duration", finite_float, "sim seconds", "sim", "duration_s")
    _from_yaml(g, "--seed", int, "ASM noise seed", "asm", "seed")
    g.add_argument(
        "--activity",
        choices=values(Activity),
        help="ASM activity A(t): k_over_d (Eq. 14), progress (approach speed), bearing "
        f"(the goal's bearing, Sec. 5) (default: {yaml_default('asm', 'activity')})",
    )
    g.add_argument("--goal", type=finite_float, nargs=2, metavar=("X", "Y"), help="goal (m)")
    g.add_argument("--controller", choices=("asm", "constant", "none"), default="asm")
    g.add_argument("--omega", type=finite_float, help="rad/s for --controller constant")
    g.add_argument("--realtime", action="store_true", help="pace the simulator by the wall clock")
    g.add_argument("--rtf", type=finite_float, help="real-time factor for --realtime")
    g.add_argument("--params", type=Path, help="YAML of overrides: {sim: {...}, asm: {...}}")
    g.add_argument(
        "--attractors",
        metavar="auto|A,B,...",
        help="ASM attractors (rad/s), or 'auto': one per behavioural band of --characterization",
    )
    g.add_argument(
        "--characterization",
        type=Path,
        default=REPO / "results" / "characterize" / "characterization.csv",
        help="characterization.csv for --attractors auto (default: the committed one)",
    )
    g.add_argument(
        "--composition",
        choices=[c.value for c in Composition],
        help="processes: one process per node (default for a trial); composed: the trial's "
        "nodes in one process with intra-process delivery, the same messages "
        "(default for --experiment; not with --controller none or --foxglove)",
    )
    g.add_argument("--quiet", action="store_true", help="no progress line")


def add_recording_options(ap: argparse.ArgumentParser) -> None:
    """Where the trial is recorded, and what."""
    g = _group(ap, "recording", add_recording_options)
    g.add_argument("--bag", type=Path, help="run directory (default bags/trial_<time>)")
    g.add_argument("--no-record", action="store_true", help="start no recorder")
    g.add_argument(
        "--record-all",
        action="store_true",
        help="record every topic on the domain, not only the graph's own",
    )
    g.add_argument(
        "--streams",
        choices=[s.value for s in Streams],
        default=Streams.FULL.value,
        help="full: every topic of the contract; lean: no viewer topics, the tip once per "
        "control period (config/streams_lean.yaml: bags ~8x smaller, the graph ~15 %% faster)",
    )


def add_viewing_options(ap: argparse.ArgumentParser) -> None:
    """Watching the trial live (Foxglove) or afterwards (its video)."""
    g = _group(ap, "viewing", add_viewing_options)
    g.add_argument(
        "--foxglove",
        type=int,
        nargs="?",
        const=-1,
        metavar="PORT",
        help="watch live: a Foxglove WebSocket server "
        f"(default port: {yaml_default('foxglove', 'port')})",
    )
    g.add_argument(
        "--foxglove-host",
        metavar="HOST",
        help="address the Foxglove server listens on "
        f"(default {yaml_default('foxglove', 'host')}: this machine only)",
    )
    g.add_argument(
        "--video",
        nargs="?",
        type=Path,
        const=Path("trial.mp4"),
        metavar="FILE",
        help="render the trial's video from its bag afterwards (default <run dir>/trial.mp4)",
    )


def add_experiment_options(ap: argparse.ArgumentParser) -> None:
    """Campaigns of trials: which experiment, its values, where it runs."""
    g = _group(ap, "experiments", add_experiment_options)
    g.add_argument(
        "--experiment", choices=("trial", "characterize", "noise-sweep", "grid"), default="trial"
    )
    g.add_argument(
        "--grid",
        type=grid_entry,
        action="append",
        default=[],
        metavar="NAME=V1,V2",
        help="grid: an ASM parameter and its values (repeat for more parameters)",
    )
    g.add_argument(
        "--omegas",
        type=number_grid(),
        default="0:60:2.5",
        help="characterize: a:b:step or a,b,...",
    )
    g.add_argument(
        "--sigmas",
        type=float_list,
        default=",".join(f"{s:g}" for s in SIGMAS),
        help="noise-sweep: comma list (default: the paper's)",
    )
    g.add_argument("--trials", type=int_in(1), default=20, help="noise-sweep: trials per sigma")
    g.add_argument("--jobs", type=int_in(1), default=os.cpu_count() or 1, help="graphs at a time")
    g.add_argument("--dask-scheduler", metavar="ADDRESS", help="run trials on a Dask cluster")
    g.add_argument("--out", type=Path, help="experiment output directory")


def check_args(ap: argparse.ArgumentParser, args: argparse.Namespace) -> None:
    """The combinations of options that cannot work: one line (``ap.error``, exit 2)."""
    if args.experiment != "trial" and args.out is None:
        ap.error(f"--experiment {args.experiment} needs --out DIR")
    args.grid = dict(args.grid)
    known = grid_names()
    unknown = [n for n in args.grid if n not in known]
    if unknown:
        ap.error(
            f"--grid {unknown[0]}: not a numeric ASM parameter (sigma has --sigmas; "
            f"known: {', '.join(known)})"
        )
    if args.experiment == "grid" and not args.grid:
        ap.error("--experiment grid needs at least one --grid NAME=V1,V2")
    if args.experiment != "trial" and (args.foxglove is not None or args.video):
        ap.error("--foxglove and --video watch one trial: not with --experiment")
    if args.foxglove is not None and not -1 <= args.foxglove <= 65535:
        ap.error(f"--foxglove {args.foxglove}: a port is 0..65535")
    if args.foxglove_host and args.foxglove is None:
        ap.error("--foxglove-host needs --foxglove")
    if args.video and args.no_record:
        ap.error("--video renders the trial's bag: not with --no-record")
    if args.streams is Streams.LEAN and (args.foxglove is not None or args.video):
        ap.error("--streams lean publishes no frames or markers: not with --foxglove or --video")
    if args.streams is Streams.LEAN and args.experiment == "characterize":
        ap.error("--streams lean samples the tip at the control rate; Fig. 4 needs it at 100 Hz")


def grid_names() -> list[str]:
    """The ASM parameters a --grid may vary: the numeric ones but sigma (--sigmas) and
    the seed."""
    from hopper_asm.asm_params import ASM_SPECS

    return sorted(s.name for s in ASM_SPECS if s.kind is float and s.name not in ("sigma", "seed"))


def resolve_attractors(args) -> list[float] | None:
    """--attractors as rad/s values; 'auto' places them from the characterization."""
    if args.attractors is None:
        return None
    if args.attractors != "auto":
        try:
            return [float(x) for x in args.attractors.split(",")]
        except ValueError:
            raise ParameterError(f"--attractors {args.attractors}: 'auto' or numbers") from None
    from hopper_asm.attractor_placement import PlacementError, auto_attractors

    try:
        attractors, found = auto_attractors(args.characterization)
    except PlacementError as e:
        raise ParameterError(f"--attractors auto: {e}") from None
    print(
        f"hopper: attractors {attractors} rad/s from {args.characterization}: "
        + ", ".join(b.describe() for b in found),
        flush=True,
    )
    return attractors


def overrides_from(args) -> dict[str, dict]:
    o: dict[str, dict] = {role: {} for role in ROLES}
    if args.streams is Streams.LEAN:
        read_overrides(LEAN_STREAMS, o, "--streams lean")
    if args.params:
        read_overrides(args.params, o)
    if args.sigma is not None:
        o["asm"]["sigma"] = args.sigma
    if args.seed is not None:
        o["asm"]["seed"] = args.seed
    if args.activity is not None:
        o["asm"]["activity"] = args.activity
    if args.duration is not None:
        o["sim"]["duration_s"] = args.duration
    if args.goal:
        o["sim"]["goal_x_m"], o["sim"]["goal_y_m"] = args.goal
    if args.omega is not None:
        o["constant"]["omega_rad_s"] = args.omega
    if args.controller == "none":
        # An outside controller may take a person a while to start.
        o["sim"].setdefault("startup_timeout_s", 3600.0)
    if args.record_all:
        o["recorder"]["record_all"] = True
    if args.realtime:
        o["sim"]["mode"] = contract.Mode.REALTIME.value
    if args.rtf is not None:
        o["sim"]["real_time_factor"] = args.rtf
    if args.foxglove not in (None, -1):  # -1: --foxglove without a port
        o["foxglove"]["port"] = args.foxglove
    if args.foxglove_host:
        o["foxglove"]["host"] = args.foxglove_host
    attractors = resolve_attractors(args)
    if attractors is not None:
        o["asm"]["attractors_rad_s"] = attractors
    return o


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


def experiment_jobs(args) -> list:
    """The campaign's jobs of ``--experiment`` (ParameterError for a bad value)."""
    from hopper_sim.launch import campaign
    from hopper_sim.launch.trial_runner import check_jobs
    from hopper_sim.nodes.sim_params import sim_params

    duration = args.duration if args.duration is not None else sim_params()["duration_s"]
    extra = overrides_from(args)
    sigmas = args.sigmas
    if args.experiment == "characterize":
        jobs = campaign.characterize_jobs(args.omegas, duration, extra)
    elif args.experiment == "grid":
        jobs = campaign.grid_jobs(sigmas, args.grid, args.trials, duration, extra)
    else:
        jobs = campaign.noise_sweep_jobs(sigmas, args.trials, duration, extra)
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
    t0 = time.monotonic()

    def on_done(outcome):
        if outcome["status"] != Status.FINISHED.value:
            failed.append(outcome)
            tqdm.write(f"{PROG}: {outcome['name']}: {outcome['status']}", file=sys.stderr)
        bar.update(1)

    stop = threading.Event()

    def on_signal(signum, _frame):
        # only set a flag: see campaign.run_campaign on exceptions raised from handlers
        stop.set()

    for sig in contract.STOP_SIGNALS:  # SIGTERM stops the campaign like Ctrl-C
        signal.signal(sig, on_signal)
    try:
        campaign.run_campaign(jobs, args.out, args.jobs, args.dask_scheduler, on_done, stop)
    except (KeyboardInterrupt, campaign.Stopped):
        print(f"{PROG}: interrupted; complete runs are kept, rerun to resume", file=sys.stderr)
        return ExitCode.INTERRUPTED
    finally:
        bar.close()
    report_experiment(args, time.monotonic() - t0)
    if failed:
        print(
            f"{PROG}: {len(failed)} run(s) failed: {[f['name'] for f in failed]}", file=sys.stderr
        )
        return ExitCode.FAILURE
    return ExitCode.OK


def report_experiment(args, wall_s: float) -> None:
    """Analyse the campaign's bags and say where the tables and figures are."""
    from hopper_sim.analysis import cli as analysis

    if args.experiment == "characterize":
        analysis.analyse_characterization(args.out, args.out)
        print(f"hopper: {args.out / 'characterization.csv'} and Figs. 4-6 ({wall_s:.0f} s)")
    elif args.experiment == "grid":
        names = list(args.grid)
        cells = analysis.analyse_grid(args.out, args.out, names)
        b = cells[0]
        setting = ", ".join(f"{n} = {b[n]:g}" for n in names)
        print(
            f"hopper: {len(cells)} cells, {args.out / 'grid.csv'}, {args.out / 'fig_grid.png'} "
            f"({wall_s:.0f} s)\n  best: sigma = {b['sigma']:g}, {setting}: average distance "
            f"{b['mean_distance_m']:.3f} m, minimum {b['min_distance_m']:.3f} m, "
            f"unstable {b['unstable_pct']:.0f} % ({b['trials']} trials)"
        )
    else:
        rows = analysis.analyse(args.out, args.out)
        print(
            f"hopper: {len(rows)} trials, {args.out / 'summary.csv'}, Figs. 8-10 ({wall_s:.0f} s)"
        )


def build_trial(args):
    """The trial's spec and graph, every parameter checked; nothing started yet."""
    from hopper_sim.launch.trial_runner import TrialGraph, TrialSpec, wait_for_subscriber

    run_dir = args.bag or REPO / "bags" / datetime.now().strftime("trial_%Y%m%d_%H%M%S")
    spec = TrialSpec(
        run_dir=run_dir,
        controller=args.controller,
        record=not args.no_record,
        foxglove=args.foxglove is not None,
        overrides=overrides_from(args),
        composition=args.composition,
    )
    # The demo's progress monitor must see the trial from its first reading.
    sim = spec.overrides["sim"]
    wait_for_subscriber(sim, contract.MONITOR_NODE, [contract.GOAL_DISTANCE])
    return spec, TrialGraph(spec)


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
    if args.experiment != "trial":
        return run_experiment(args)
    try:
        spec, trial = build_trial(args)
    except (ParameterError, OSError) as e:
        print(f"{PROG}: {e}", file=sys.stderr)
        return ExitCode.USAGE
    from hopper_sim.launch.monitor import TrialMonitor

    monitor = TrialMonitor(trial.domain_id)
    print(f"hopper: run directory {spec.run_dir} (ROS_DOMAIN_ID={trial.domain_id})", flush=True)
    if spec.foxglove:
        print_foxglove(spec)
    if args.controller == "none":
        print(
            f"hopper: no controller started; the simulator waits for a publisher of "
            f"{contract.ROTOR_COMMAND} on ROS_DOMAIN_ID={trial.domain_id}, e.g.\n"
            f"  ROS_DOMAIN_ID={trial.domain_id} ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST "
            f"{sys.executable} {REPO / 'hopper_asm' / 'examples' / 'outside_controller.py'}",
            flush=True,
        )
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
    return ExitCode.FAILURE if failed else ExitCode.OK
