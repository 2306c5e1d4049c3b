"""Run the hopper node graph (run_demo.py, hopper-demo): by default one trial of the
paper's setting (goal (1, 1), sigma = 150, 250 s sim time, lockstep, ASM controller), one
process per node.

Experiments (each run its own recorded graph on its own ROS domain):
  --experiment characterize --omegas 0:60:2.5 --duration 10 --out DIR    (Sec. 3.2, Figs. 4-6)
  --experiment noise-sweep --sigmas 50,100,150,200 --trials 20 --duration 250 --out DIR
                                                                       (Sec. 4, Figs. 8-10)
  --experiment grid --sigmas 100,150 --grid k=0.5,1,2 [--grid NAME=...] --trials 5 --out DIR
                                           (the sweep at every ASM setting; the best one)
add --jobs N (graphs at a time, default: cores) or --dask-scheduler ADDRESS.
--attractors auto places the ASM attractors from a characterization.csv (--characterization).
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

from hopper_sim.common import contract
from hopper_sim.common.cli import OneLineParser
from hopper_sim.common.contract import Composition, Outcome, Status
from hopper_sim.common.param_spec import ParameterError
from hopper_sim.experiments.overrides import LEAN_STREAMS, ROLES, Streams, read_overrides

REPO = contract.REPO_ROOT
PROG = "run_demo"


def parse_args(argv=None) -> argparse.Namespace:
    ap = OneLineParser(
        prog=PROG, description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    ap.add_argument("--sigma", type=float, help="ASM noise std (default: asm_node.yaml, 150)")
    ap.add_argument("--duration", type=float, help="sim seconds (default: sim_node.yaml, 250)")
    ap.add_argument("--seed", type=int, help="ASM noise seed (default: asm_node.yaml, 0)")
    ap.add_argument("--goal", type=float, nargs=2, metavar=("X", "Y"), help="goal (m)")
    ap.add_argument("--controller", choices=("asm", "constant", "none"), default="asm")
    ap.add_argument("--omega", type=float, help="rad/s for --controller constant")
    ap.add_argument("--realtime", action="store_true", help="pace the simulator by the wall clock")
    ap.add_argument("--rtf", type=float, help="real-time factor for --realtime")
    ap.add_argument("--bag", type=Path, help="run directory (default bags/trial_<time>)")
    ap.add_argument("--no-record", action="store_true", help="start no recorder")
    ap.add_argument(
        "--record-all",
        action="store_true",
        help="record every topic on the domain, not only the graph's own",
    )
    ap.add_argument(
        "--foxglove",
        type=int,
        nargs="?",
        const=-1,
        metavar="PORT",
        help="watch live: a Foxglove WebSocket server (default port: foxglove_bridge.yaml, 8765)",
    )
    ap.add_argument(
        "--foxglove-host",
        metavar="HOST",
        help="address the Foxglove server listens on (default 127.0.0.1: this machine only)",
    )
    ap.add_argument(
        "--video",
        nargs="?",
        type=Path,
        const=Path("trial.mp4"),
        metavar="FILE",
        help="render the trial's video from its bag afterwards (default <run dir>/trial.mp4)",
    )
    ap.add_argument("--params", type=Path, help="YAML of overrides: {sim: {...}, asm: {...}}")
    ap.add_argument(
        "--streams",
        choices=[s.value for s in Streams],
        default=Streams.FULL.value,
        help="full: every topic of the contract; lean: no viewer topics, the tip once per "
        "control period (config/streams_lean.yaml: bags ~8x smaller, the graph ~15 %% faster)",
    )
    ap.add_argument(
        "--composition",
        choices=[c.value for c in Composition],
        help="processes: one process per node (default for a trial); composed: the trial's "
        "nodes in one process with intra-process delivery, the same messages "
        "(default for --experiment; not with --controller none or --foxglove)",
    )
    ap.add_argument("--quiet", action="store_true", help="no progress line")
    ap.add_argument(
        "--experiment", choices=("trial", "characterize", "noise-sweep", "grid"), default="trial"
    )
    ap.add_argument(
        "--grid",
        action="append",
        default=[],
        metavar="NAME=V1,V2",
        help="grid: an ASM parameter and its values (repeat for more parameters)",
    )
    ap.add_argument(
        "--attractors",
        metavar="auto|A,B,...",
        help="ASM attractors (rad/s), or 'auto': one per behavioural band of --characterization",
    )
    ap.add_argument(
        "--characterization",
        type=Path,
        default=REPO / "results" / "characterize" / "characterization.csv",
        help="characterization.csv for --attractors auto (default: the committed one)",
    )
    ap.add_argument("--omegas", default="0:60:2.5", help="characterize: a:b:step or a,b,...")
    ap.add_argument("--sigmas", default="50,100,150,200", help="noise-sweep: comma list")
    ap.add_argument("--trials", type=int, default=20, help="noise-sweep: trials per sigma")
    ap.add_argument("--jobs", type=int, default=os.cpu_count() or 1, help="graphs at a time")
    ap.add_argument("--dask-scheduler", metavar="ADDRESS", help="run trials on a Dask cluster")
    ap.add_argument("--out", type=Path, help="experiment output directory")
    args = ap.parse_args(argv)
    args.streams = Streams(args.streams)
    default = Composition.PROCESSES if args.experiment == "trial" else Composition.COMPOSED
    args.composition = Composition(args.composition) if args.composition else default
    check_args(ap, args)
    return args


def check_args(ap: argparse.ArgumentParser, args: argparse.Namespace) -> None:
    """The combinations of options that cannot work: one line (``ap.error``, exit 2)."""
    if args.experiment != "trial" and args.out is None:
        ap.error(f"--experiment {args.experiment} needs --out DIR")
    if args.jobs < 1 or args.trials < 1:
        ap.error("--jobs and --trials must be >= 1")
    try:
        args.grid = parse_grid(args.grid)
    except ValueError as e:
        ap.error(str(e))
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


def parse_grid(items: list[str]) -> dict[str, list[float]]:
    """['k=0.5,1,2', ...] -> {'k': [0.5, 1.0, 2.0], ...} (ASM parameters)."""
    from hopper_asm.asm_params import ASM_SPECS

    known = {s.name: s for s in ASM_SPECS}
    grid: dict[str, list[float]] = {}
    for item in items:
        name, _, values = item.partition("=")
        spec = known.get(name)
        if spec is None or spec.kind is not float or name in ("sigma", "seed"):
            raise ValueError(
                f"--grid {item}: not a numeric ASM parameter (sigma has --sigmas; "
                f"known: {', '.join(sorted(n for n, s in known.items() if s.kind is float))})"
            )
        try:
            grid[name] = [float(v) for v in values.split(",")]
        except ValueError:
            raise ValueError(f"--grid {item}: values must be numbers, e.g. k=0.5,1,2") from None
    return grid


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
        o["sim"]["mode"] = "realtime"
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


def summarize_bag(run_dir: Path) -> str:
    """The trial's numbers from its bag (the offline analysis), its figure beside it, and
    the bag check (recorded against published counts); returns the check's verdict."""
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
    verdict, rows = check(run_dir)
    off = {t: got - n for t, (n, got) in rows.items() if got != n}
    print(f"  bag check: {verdict}" + (f" (recorded - published: {off})" if off else ""))
    return verdict


def print_foxglove(spec) -> None:
    """Where the live view is, and a warning when it is open beyond this machine."""
    from hopper_sim.experiments.trial_runner import node_params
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


def parse_numbers(text: str, option: str) -> list[float]:
    """'a,b,...' as numbers (ParameterError naming ``option`` otherwise)."""
    try:
        return [float(x) for x in text.split(",")]
    except ValueError:
        raise ParameterError(f"{option} {text}: must be numbers separated by commas") from None


def experiment_jobs(args) -> list:
    """The campaign's jobs of ``--experiment`` (ParameterError for a bad value)."""
    from hopper_sim.analysis.characterization import parse_omegas
    from hopper_sim.experiments import campaign
    from hopper_sim.experiments.trial_runner import check_jobs
    from hopper_sim.nodes.sim_params import sim_params

    duration = args.duration if args.duration is not None else sim_params()["duration_s"]
    extra = overrides_from(args)
    sigmas = parse_numbers(args.sigmas, "--sigmas")
    if args.experiment == "characterize":
        jobs = campaign.characterize_jobs(parse_omegas(args.omegas), duration, extra)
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
    from hopper_sim.experiments import campaign

    try:
        jobs = experiment_jobs(args)
    except ParameterError as e:
        print(f"{PROG}: {e}", file=sys.stderr)
        return 2
    with ExitStack() as held:
        # Held over the campaign and its analysis, taken before the progress bar or any file.
        try:
            held.enter_context(campaign.hold_out_dir(args.out))
        except campaign.Busy as e:
            print(f"{PROG}: {e}", file=sys.stderr)
            return 2
        except OSError as e:
            print(f"{PROG}: --out {args.out}: {e.strerror or e}", file=sys.stderr)
            return 2
        return run_held_experiment(args, jobs)


def run_held_experiment(args, jobs) -> int:
    """run_experiment's campaign and report, ``args.out`` held."""
    from tqdm import tqdm

    from hopper_sim.experiments import campaign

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

    signal.signal(signal.SIGINT, on_signal)
    signal.signal(signal.SIGTERM, on_signal)  # SIGTERM stops the campaign like Ctrl-C
    try:
        campaign.run_campaign(jobs, args.out, args.jobs, args.dask_scheduler, on_done, stop)
    except (KeyboardInterrupt, campaign.Stopped):
        print(f"{PROG}: interrupted; complete runs are kept, rerun to resume", file=sys.stderr)
        return 130
    finally:
        bar.close()
    report_experiment(args, time.monotonic() - t0)
    if failed:
        print(
            f"{PROG}: {len(failed)} run(s) failed: {[f['name'] for f in failed]}", file=sys.stderr
        )
        return 1
    return 0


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
    from hopper_sim.experiments.trial_runner import TrialGraph, TrialSpec, wait_for_subscriber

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

    signal.signal(signal.SIGINT, on_signal)
    signal.signal(signal.SIGTERM, on_signal)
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
        return 2
    from hopper_sim.experiments.monitor import TrialMonitor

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
        return 1
    st = monitor.status
    print(f"hopper: {outcome}" + (f": {st.reason}" if st and st.reason else ""))
    if st is not None:
        print(
            f"  commands applied {st.commands_applied}; rejected: non-finite "
            f"{st.rejected_non_finite}, out of range {st.rejected_out_of_range}, stale "
            f"{st.rejected_stale}, from another controller {st.rejected_foreign}"
        )
    verdict = "ok"
    if spec.record:
        verdict = summarize_bag(spec.run_dir)
        if args.video:
            render_video(spec.run_dir, args.video, args.quiet)
    else:
        m = monitor.metrics
        print(
            f"  readings {m.readings}, mean distance {m.mean_distance_m:.3f} m, "
            f"min distance {m.min_distance_m:.3f} m, final distance {m.distance_m:.3f} m"
        )
    print(f"  logs and parameters in {spec.run_dir}; exit codes {codes}")
    return 1 if verdict in ("lost", "extra") else 0
