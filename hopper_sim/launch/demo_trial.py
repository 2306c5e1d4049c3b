"""One trial of run_demo.py (hopper-demo): the graph built from the parsed options, run
with its progress line, its outcome, bag check, figure and video reported."""

from __future__ import annotations

import os
import signal
import sys
import time
from datetime import datetime
from pathlib import Path

from hopper_sim.common import contract
from hopper_sim.common.contract import ExitCode, Outcome, Status
from hopper_sim.common.param_spec import ParameterError
from hopper_sim.launch.demo_options import PROG
from hopper_sim.launch.demo_overrides import overrides_from

REPO = contract.REPO_ROOT


def run_one_trial(args) -> int:
    """One recorded trial of the parsed options: built, every parameter checked (a bad
    one: one line, exit 2), run with a progress line a second, reported: the exit code."""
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


def summarize_bag(run_dir: Path):
    """The trial's numbers from its bag (the offline analysis), its figure beside it, and
    the bag check (recorded against published counts); returns the check's ``Verdict``."""
    from hopper_sim.analysis.figures import fig_trial
    from hopper_sim.analysis.trials import load_trial, summary_row
    from hopper_sim.recording.bag_check import check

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
