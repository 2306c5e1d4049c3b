#!/usr/bin/env python3
"""Run the hopper node graph: by default one trial of the paper's setting (goal (1, 1),
sigma = 150, 250 s sim time, lockstep, ASM controller), one process per node."""

from __future__ import annotations

import argparse
import signal
import sys
import time
from datetime import datetime
from pathlib import Path

REPO = Path(__file__).resolve().parent
sys.path.insert(0, str(REPO))

from hopper_sim.param_spec import ParameterError  # noqa: E402


def parse_args(argv=None) -> argparse.Namespace:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--sigma", type=float, help="ASM noise std (default: asm_node.yaml, 150)")
    ap.add_argument("--duration", type=float, help="sim seconds (default: sim_node.yaml, 250)")
    ap.add_argument("--seed", type=int, help="ASM noise seed")
    ap.add_argument("--goal", type=float, nargs=2, metavar=("X", "Y"), help="goal (m)")
    ap.add_argument("--controller", choices=("asm", "constant", "none"), default="asm")
    ap.add_argument("--omega", type=float, help="rad/s for --controller constant")
    ap.add_argument("--realtime", action="store_true", help="pace the simulator by the wall clock")
    ap.add_argument("--rtf", type=float, help="real-time factor for --realtime")
    ap.add_argument("--bag", type=Path, help="run directory (default bags/trial_<time>)")
    ap.add_argument("--no-record", action="store_true", help="start no recorder")
    ap.add_argument("--params", type=Path, help="YAML of overrides: {sim: {...}, asm: {...}}")
    ap.add_argument("--quiet", action="store_true", help="no progress line")
    return ap.parse_args(argv)


def overrides_from(args) -> dict[str, dict]:
    import yaml

    o: dict[str, dict] = {"sim": {}, "asm": {}, "constant": {}, "recorder": {}}
    if args.params:
        extra = yaml.safe_load(args.params.read_text()) or {}
        for role, values in extra.items():
            if role not in o or not isinstance(values, dict):
                raise ParameterError(
                    f"{args.params}: top-level keys must be sim, asm, constant, recorder"
                )
            o[role].update(values)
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
    # The demo's progress monitor must see the trial from its first reading.
    o["sim"].setdefault("wait_for_subscriptions", "hopper_demo_monitor@/hopper/goal_distance")
    if args.controller == "none":
        # An outside controller may take a person a while to start.
        o["sim"].setdefault("startup_timeout_s", 3600.0)
    if args.realtime:
        o["sim"]["mode"] = "realtime"
    if args.rtf is not None:
        o["sim"]["real_time_factor"] = args.rtf
    return o


def summarize_bag(run_dir: Path) -> None:
    """The trial's numbers from its bag (the offline analysis), and its figure beside it."""
    from hopper_sim.analysis import fig_trial, load_trial, summary_row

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


def main(argv=None) -> int:
    args = parse_args(argv)
    from hopper_sim.trial_runner import TrialGraph, TrialSpec

    run_dir = args.bag or REPO / "bags" / datetime.now().strftime("trial_%Y%m%d_%H%M%S")
    try:
        spec = TrialSpec(
            run_dir=run_dir,
            controller=args.controller,
            record=not args.no_record,
            overrides=overrides_from(args),
        )
        trial = TrialGraph(spec)
    except (ParameterError, OSError) as e:
        print(f"run_demo: {e}", file=sys.stderr)
        return 2

    stopping = {"signal": None}

    def on_signal(signum, _frame):
        stopping["signal"] = signum

    signal.signal(signal.SIGINT, on_signal)
    signal.signal(signal.SIGTERM, on_signal)
    from hopper_sim.monitor import TrialMonitor

    monitor = TrialMonitor(trial.domain_id)
    print(f"hopper: run directory {run_dir} (ROS_DOMAIN_ID={trial.domain_id})", flush=True)
    if args.controller == "none":
        print(
            f"hopper: no controller started; the simulator waits for a publisher of "
            f"/hopper/rotor_command on ROS_DOMAIN_ID={trial.domain_id}, e.g.\n"
            f"  ROS_DOMAIN_ID={trial.domain_id} ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST "
            f"{sys.executable} {REPO / 'hopper_asm' / 'examples' / 'outside_controller.py'}",
            flush=True,
        )
    last = [0.0]

    def poll():
        if stopping["signal"] is not None:
            raise KeyboardInterrupt
        if not args.quiet and time.monotonic() - last[0] > 1.0:
            last[0] = time.monotonic()
            print("  " + monitor.line(), flush=True)

    outcome = "interrupted"
    try:
        trial.start()
        outcome = trial.wait(poll)
    except KeyboardInterrupt:
        outcome = "interrupted"
    finally:
        codes = trial.stop()
        monitor.close()
    if outcome.startswith("failed:"):
        name = outcome.split(":", 1)[1]
        node = next(n for n in trial.graph.nodes if n.name == name)
        print(
            f"run_demo: node '{name}' failed (exit {node.returncode()}); last log lines:\n"
            f"{node.log_tail(5)}",
            file=sys.stderr,
        )
        return 1
    st = monitor.status
    print(f"hopper: {outcome}: {st.reason if st else ''}")
    m = monitor.metrics
    if spec.record:
        summarize_bag(run_dir)
    else:
        print(
            f"  readings {m.readings}, mean distance {m.mean_distance_m:.3f} m, "
            f"min distance {m.min_distance_m:.3f} m, final distance {m.distance_m:.3f} m"
        )
    print(f"  logs and parameters in {run_dir}; exit codes {codes}")
    return 0 if outcome in ("finished", "interrupted") else 1


if __name__ == "__main__":
    sys.exit(main())
