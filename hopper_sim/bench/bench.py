"""Benchmark: the whole path against the bare physics, side by side in one run.

    python -m hopper_sim.bench.bench [--duration S] [--campaign 4,8] [--campaign-duration S]
        [--sweep-trials 2] [--sweep-duration 250] [--sweep-sigmas 50,100,150,200]
    python -m hopper_sim.bench.bench --sweep-only [--sweep-trials N ...]
    python -m hopper_sim.bench.bench --instructions [--instructions-runs 2,8]
    python -m hopper_sim.bench.bench --rows

Prints a table (real-time factor = sim s / wall s), then the ratios: each graph row against
the bare core (row 2's path) on the same commands (the rotor omegas the graph applied:
the same trial's physics), run just before and just after it. The rows: ``rows.ROWS``
(``--rows`` prints them), run by ``bench.rows`` and printed by ``bench.report``; this
module is the command line. Row 11 runs the paper's campaign through run_demo right
after the bare core and prints ``campaign / floor`` and where its time went
(``bench.sweep``); ``--sweep-only``: the core and that row alone.

``--instructions`` counts instead of timing (hopper_sim.bench.instructions): the
instructions per sim second of the core and of the composed graph under callgrind, the
same count whatever the VM's speed.
"""

from __future__ import annotations

import argparse
import os
import platform
import tempfile
from pathlib import Path

from hopper_sim.bench import instructions, report, rows, sweep
from hopper_sim.body.native_step import PhysicsStep
from hopper_sim.common.cli import OneLineParser, count_list, float_list, int_in, spec_value
from hopper_sim.common.contract import ExitCode
from hopper_sim.common.lazy_pybullet import pb
from hopper_sim.common.paper import PAPER_SIGMAS, TRIAL_DURATION_S
from hopper_sim.launch.workers import interruptible
from hopper_sim.nodes.sim_params import SIM_SPECS, sim_params
from hopper_sim.science.calibration.statements import load_config


def parse_args(argv=None):
    """The options, every one checked before anything runs (one line, exit 2)."""
    duration = spec_value(SIM_SPECS, "duration_s")  # a trial's duration the simulator accepts
    ap = OneLineParser(
        prog="hopper-bench", description=__doc__, formatter_class=argparse.RawTextHelpFormatter
    )
    ap.add_argument("--rows", action="store_true", help="list the rows and what each measures")
    ap.add_argument("--duration", type=duration, default=30.0, help="sim seconds per measured run")
    ap.add_argument(
        "--campaign", type=count_list, default="4,8,16", help="campaign sizes ('' to skip)"
    )
    ap.add_argument(
        "--campaign-duration", type=duration, default=5.0, help="sim seconds of each campaign trial"
    )
    ap.add_argument("--repeats", type=int_in(1), default=3, help="runs of each graph row (medians)")
    ap.add_argument(
        "--calibration-jobs", type=int_in(0), default=2, help="workers of row 9 (0: skip it)"
    )
    ap.add_argument("--goal-jobs", type=int_in(0), default=2, help="workers of row 10 (0: skip it)")
    ap.add_argument(
        "--sweep-trials", type=int_in(0), default=2,
        help="row 11: trials per sigma of the paper's campaign (0: skip it)",
    )  # fmt: skip
    ap.add_argument(
        "--sweep-duration", type=duration, default=TRIAL_DURATION_S, help="row 11: sim s a trial"
    )
    ap.add_argument(
        "--sweep-sigmas", type=float_list, default=",".join(f"{s:g}" for s in PAPER_SIGMAS),
        help="row 11: the campaign's sigmas",
    )  # fmt: skip
    ap.add_argument("--sweep-jobs", type=int_in(1), default=2, help="row 11: --jobs")
    ap.add_argument(
        "--sweep-core-duration", type=duration, default=sweep.CORE_SIM_S,
        help="row 11: sim s of each bare-core run before and after the campaign",
    )  # fmt: skip
    ap.add_argument(
        "--sweep-only", action="store_true",
        help="only the bare core (row 2) and row 11: campaign / floor and its breakdown",
    )  # fmt: skip
    ap.add_argument(
        "--instructions", action="store_true",
        help="count the instructions per sim second of the core and the composed graph under "
        "callgrind instead (no timed rows; valgrind needed; ~13 min here)",
    )  # fmt: skip
    ap.add_argument(
        "--instructions-runs", type=instruction_runs,
        default=",".join(f"{s:g}" for s in instructions.DEFAULT_RUNS_S),
        help="sim s of the short and the long run of each path under callgrind",
    )  # fmt: skip
    args = ap.parse_args(argv)
    if args.instructions:
        missing = instructions.missing_tools()
        if missing:
            ap.error(f"--instructions needs {' and '.join(missing)} (Debian's valgrind package)")
    return args


def instruction_runs(text: str) -> tuple[float, float]:
    """``--instructions-runs short,long``: two trial durations the simulator accepts."""
    try:
        short, long = (float(x) for x in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"{text!r}: two sim durations in s, short,long (e.g. 2,8)"
        ) from None
    if not 0 < short < long:
        raise argparse.ArgumentTypeError(f"{text!r}: 0 < short < long")
    for value in text.split(","):  # each a trial's duration the simulator accepts
        spec_value(SIM_SPECS, "duration_s")(value)
    return short, long


@interruptible("hopper-bench")
def main(argv=None) -> int:
    args = parse_args(argv)
    if args.rows:
        print("\n".join(f"{k:>3} {label}: {what}" for k, (label, what) in rows.ROWS.items()))
        return ExitCode.OK
    if args.instructions:
        runs = args.instructions_runs
        instructions.print_instructions(instructions.bench_instructions(runs), runs)
        return ExitCode.OK
    sim = sim_params()
    print(
        f"machine: {platform.machine()}, {os.cpu_count()} cores, Python {platform.python_version()}"
        f", pybullet {pb.getAPIVersion()}, physics dt 1/{round(1 / sim['physics_dt_s'])} s, "
        f"control period {sim['control_dt_s']:g} s"
    )
    if args.sweep_only:
        if args.sweep_trials:
            warm_up = sweep.WARM_UP_SIM_S  # untimed: see its comment
            rows.bench_core(warm_up, PhysicsStep.NATIVE)
            sweep.print_sweep(*rows.bench_sweep(args))
        return ExitCode.OK
    _, floor = rows.bench_core(args.duration, PhysicsStep.PYTHON, floor=True)
    py_core, _ = rows.bench_core(args.duration, PhysicsStep.PYTHON)
    core, _ = rows.bench_core(args.duration, PhysicsStep.NATIVE)
    campaign_row = rows.bench_sweep(args) if args.sweep_trials else None
    with tempfile.TemporaryDirectory(prefix="hopper-bench-") as tmp:
        tmp = Path(tmp)
        graphs = {
            key: rows.bench_row(args.duration, tmp / key, args.repeats, **kw)
            for key, kw in rows.GRAPH_RUNS.items()
        }
        camp = rows.bench_campaign(args.campaign, args.campaign_duration, tmp)
    cal_cfg = load_config()
    calibration = {
        step: rows.bench_calibration(step, args.calibration_jobs, cal_cfg) for step in PhysicsStep
    } if args.calibration_jobs else {}  # fmt: skip
    report.print_table(floor, core, py_core, graphs)
    if campaign_row is not None:
        sweep.print_sweep(*campaign_row)
    report.print_graphs(graphs)
    report.print_calibration(calibration, cal_cfg, args.calibration_jobs)
    report.print_campaign(camp, args.campaign, args.campaign_duration)
    if args.goal_jobs:
        report.print_goal_score(rows.bench_goal_score(args.goal_jobs))
    return ExitCode.OK


if __name__ == "__main__":
    raise SystemExit(main())
