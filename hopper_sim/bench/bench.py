"""Benchmark: the whole path against the bare physics, side by side in one run.

    python -m hopper_sim.bench.bench [--duration S] [--campaign 4,8] [--campaign-duration S]
        [--sweep-trials 2] [--sweep-duration 250] [--sweep-sigmas 50,100,150,200]
    python -m hopper_sim.bench.bench --sweep-only [--sweep-trials N ...]
    python -m hopper_sim.bench.bench --instructions [--instructions-runs 2,8]
    python -m hopper_sim.bench.bench --rows

Prints a table (real-time factor = sim s / wall s), then the ratios: each graph row against
the bare core (row 2's path) on the same commands (the rotor omegas the graph applied:
the same trial's physics), run just before and just after it. The rows: ``ROWS``
(``--rows`` prints them). Row 11 runs the paper's campaign through run_demo right after
the bare core and prints ``campaign / floor`` and where its time went
(``bench.sweep``); ``--sweep-only``: the core and that row alone.

``--instructions`` counts instead of timing (hopper_sim.bench.instructions): the
instructions per sim second of the core and of the composed graph under callgrind, the
same count whatever the VM's speed.
"""

from __future__ import annotations

import argparse
import os
import platform
import re
import statistics
import tempfile
import threading
import time
from pathlib import Path

import pybullet as pb
import yaml

from hopper_sim.bench import instructions, sweep
from hopper_sim.bench.core_runs import applied_omegas, bench_core
from hopper_sim.body.native_step import PhysicsStep
from hopper_sim.body.robot_params import load_robot_params
from hopper_sim.common.cli import OneLineParser, count_list, float_list, int_in, spec_value
from hopper_sim.common.contract import Composition, ExitCode, expected_counts
from hopper_sim.common.paper import PAPER_SIGMAS, TRIAL_DURATION_S
from hopper_sim.common.run_layout import sim_timing_path
from hopper_sim.launch.campaign import noise_sweep_jobs, run_campaign
from hopper_sim.launch.overrides import lean_overrides
from hopper_sim.launch.trial_runner import TrialGraph, TrialSpec, node_params
from hopper_sim.launch.workers import interruptible, worker_pool
from hopper_sim.nodes.sim_params import SIM_SPECS, sim_params
from hopper_sim.recording.bag_reader import read_bag
from hopper_sim.science.calibration.body import variant
from hopper_sim.science.calibration.statements import load_config, run_duration_s, run_list
from hopper_sim.science.constant_omega import run_constant


def bench_calibration(physics_step: PhysicsStep, jobs: int, cfg: dict) -> float:
    """Body evaluations per minute: every run ``hopper-calibrate`` makes of one body
    (``cfg``'s run list, as config/calibration.yaml's: its variants and probe omegas,
    each settled, then run its duration) of the robot.yaml body, on ``jobs`` worker
    processes started before the clock starts, with ``physics_step``."""
    base = load_robot_params()
    with worker_pool(jobs) as pool:
        list(pool.map(abs, range(jobs)))  # the workers up before the clock starts
        t0 = time.perf_counter()
        futures = []
        for name, omega in run_list(cfg):
            params, angle = variant(base, cfg["perturbations"][name])
            duration_s = run_duration_s(cfg, omega)
            futures.append(
                pool.submit(run_constant, params, omega, duration_s,
                            rotor_start_angle_rad=angle, physics_step=physics_step.value)
            )  # fmt: skip
        for f in futures:
            f.result()
        minutes = (time.perf_counter() - t0) / 60
    return 1 / minutes


class RssWatch:
    """Peak resident memory (VmHWM) of each node process, polled while it runs."""

    def __init__(self, graph):
        self.graph, self.peak, self._stop = graph, {}, False
        self.thread = threading.Thread(target=self._run, daemon=True)
        self.thread.start()

    def _run(self):
        while not self._stop:
            for n in self.graph.nodes:
                try:
                    text = Path(f"/proc/{n.pid}/status").read_text()
                    kb = int(re.search(r"VmHWM:\s+(\d+)", text).group(1))
                    self.peak[n.name] = max(self.peak.get(n.name, 0), kb)
                except (OSError, AttributeError):
                    pass
            time.sleep(0.2)

    def stop(self):
        self._stop = True
        self.thread.join()


def bench_row(duration_s: float, tmp: Path, repeats: int = 3, **kw) -> dict:
    """One graph row, run ``repeats`` times, each followed by a run of the bare core on
    the same commands (the rotor omegas the graph's simulator applied, period by period:
    the same trial's physics, bit for bit): this VM's speed wanders by up to ~2x between
    runs seconds apart (the same 30 s of the graph's own physics seen taking 0.92-2.14 s),
    so each run of the graph is compared with the core runs just before and just after it
    and the row keeps the medians: ``rtf``, the ratio to the core (``core_ratio``) and the
    share of its wall time the graph spent in its own physics (``physics_share``,
    physics_s / wall_s: 1 would be a graph that costs nothing beside its physics;
    measured within one run)."""
    cores, runs = [], []
    for i in range(repeats):
        (tmp / str(i)).mkdir(parents=True)
        runs.append(bench_graph(duration_s, tmp=tmp / str(i), **kw))
        omegas = runs[0]["omegas"]
        cores.append(bench_core(duration_s, PhysicsStep.NATIVE, omegas=omegas)[0])
    before = cores[:1] + cores[:-1]  # the first run has a core after it only
    ratios = [r["rtf"] / ((a + b) / 2) for r, a, b in zip(runs, before, cores, strict=True)]
    row = sorted(runs, key=lambda r: r["rtf"])[len(runs) // 2]  # the median run
    row["core_ratio"] = statistics.median(ratios)
    row["core_rtf"] = statistics.median(cores)
    row["physics_share"] = statistics.median(r["split"][0] / r["wall_s"] for r in runs)
    if "dropped" in row:  # a loss in any run counts
        lost = [r["dropped"] for r in runs if r["dropped"]]
        row["dropped"] = lost[0] if lost else {}
    return row


def bench_graph(
    duration_s: float,
    controller: str,
    record: bool,
    tmp: Path,
    lean: bool = False,
    composition: Composition = Composition.PROCESSES,
) -> dict:
    run_dir = tmp / (
        f"{controller}_{'rec' if record else 'norec'}{'_lean' if lean else ''}_{composition.value}"
    )
    overrides = lean_overrides() if lean else {"sim": {}}
    overrides["sim"]["duration_s"] = duration_s
    spec = TrialSpec(
        run_dir=run_dir,
        controller=controller,
        record=record,
        overrides=overrides,
        composition=composition,
    )
    trial = TrialGraph(spec)
    rss = RssWatch(trial.graph)
    try:
        trial.start()
        outcome = trial.wait()
    finally:
        trial.stop()
        rss.stop()
    timing = yaml.safe_load(sim_timing_path(run_dir).read_text())
    wall = timing["trial_wall_s"]
    out = {
        "outcome": str(outcome),
        "rtf": duration_s / wall,
        "wall_s": wall,
        "rt_median_ms": timing["round_trip_median_ms"],
        "rt_p99_ms": timing["round_trip_p99_ms"],
        "split": (timing["physics_s"], timing["publish_s"], timing["wait_s"]),
        "rss_kb": rss.peak,
    }
    out["omegas"] = [node_params("constant", {})["omega_rad_s"]] if controller == "constant" else []
    if record:
        out |= recorded_stats(spec, duration_s, wall)
    return out


def recorded_stats(spec: TrialSpec, duration_s: float, wall_s: float) -> dict:
    """What the recorder of a graph row took: the counts per topic, the losses against
    what the trial published, the rates per wall second, the omegas the simulator applied."""
    counts, size = {}, 0
    for m in read_bag(spec.run_dir):
        counts[m.topic.name] = counts.get(m.topic.name, 0) + 1
        size += len(m.data)
    sim = node_params("sim", spec.overrides["sim"])
    expected = expected_counts(
        duration_s,
        sim["control_dt_s"],
        sim["tip_rate_hz"],
        sim["marker_rate_hz"],
        sim.get("state_rate_hz", 0.0),
    )
    return {
        "omegas": applied_omegas(spec.run_dir),
        "recorded": counts,
        "dropped": {t: n - counts.get(t, 0) for t, n in expected.items() if counts.get(t, 0) < n},
        "msgs_per_s": sum(counts.values()) / wall_s,
        "mb_per_s": size / 1e6 / wall_s,
    }


def bench_campaign(sizes: list[int], duration_s: float, tmp: Path) -> dict:
    """Wall s of each campaign size with --jobs 1 and 2, composed and as processes."""
    out = {}
    for n in sizes:
        for comp in Composition:
            for jobs in (1, 2):
                trials = noise_sweep_jobs([150.0], n, duration_s)
                for job in trials:
                    job.composition = comp
                t0 = time.perf_counter()
                run_campaign(trials, tmp / f"c{n}_{jobs}_{comp.value}", jobs)
                out[(n, comp, jobs)] = time.perf_counter() - t0
    return out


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
    ap.add_argument("--campaign-duration", type=duration, default=5.0)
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
        print("\n".join(f"{k:>3} {label}: {what}" for k, (label, what) in ROWS.items()))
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
            bench_core(sweep.WARM_UP_SIM_S, PhysicsStep.NATIVE)  # untimed: see sweep.WARM_UP_SIM_S
            sweep.print_sweep(*bench_sweep(args))
        return ExitCode.OK
    _, floor = bench_core(args.duration, PhysicsStep.PYTHON, floor=True)
    py_core, _ = bench_core(args.duration, PhysicsStep.PYTHON)
    core, _ = bench_core(args.duration, PhysicsStep.NATIVE)
    campaign_row = bench_sweep(args) if args.sweep_trials else None
    with tempfile.TemporaryDirectory(prefix="hopper-bench-") as tmp:
        tmp = Path(tmp)
        graphs = {
            key: bench_row(args.duration, tmp / key, args.repeats, **kw)
            for key, kw in GRAPH_RUNS.items()
        }
        camp = bench_campaign(args.campaign, args.campaign_duration, tmp)
    cal_cfg = load_config()
    calibration = {
        step: bench_calibration(step, args.calibration_jobs, cal_cfg) for step in PhysicsStep
    } if args.calibration_jobs else {}  # fmt: skip
    print_table(floor, core, py_core, graphs)
    if campaign_row is not None:
        sweep.print_sweep(*campaign_row)
    print_graphs(graphs)
    print_calibration(calibration, cal_cfg, args.calibration_jobs)
    print_campaign(camp, args.campaign, args.campaign_duration)
    if args.goal_jobs:
        print_goal_score(args.goal_jobs)
    return ExitCode.OK


def bench_sweep(args) -> tuple[dict, tuple[float, float]]:
    """Row 11 between two runs of the bare core (``--sweep-core-duration`` sim s each):
    the campaign's run and the two cores' RTFs (``sweep.print_sweep``'s arguments)."""
    core_before, _ = bench_core(args.sweep_core_duration, PhysicsStep.NATIVE)
    with tempfile.TemporaryDirectory(prefix="hopper-bench-sweep-") as tmp:
        run = sweep.run_sweep(
            Path(tmp) / "sweep", args.sweep_sigmas, args.sweep_trials, args.sweep_duration,
            args.sweep_jobs,
        )  # fmt: skip
    core_after, _ = bench_core(args.sweep_core_duration, PhysicsStep.NATIVE)
    return run, (core_before, core_after)


def print_goal_score(jobs: int) -> None:
    """Row 10: one goal-search candidate's score, timed (a store of its own, so all runs)."""
    from hopper_sim.science.goal.candidates import find_candidate, load_config, seeds
    from hopper_sim.science.goal.evaluate import evaluate
    from hopper_sim.science.goal.store import TrialStore

    cfg = load_config()
    x = find_candidate(Path("."), cfg, "start")
    with tempfile.TemporaryDirectory(prefix="hopper-bench-goal-") as tmp:
        store = TrialStore(Path(tmp) / "trials.jsonl")
        t0 = time.perf_counter()
        with worker_pool(jobs) as pool:
            evaluate(pool, load_robot_params(), cfg, [x], store, gate=False)
        wall = time.perf_counter() - t0
    trials = len(seeds(cfg, held_out=False))
    print(
        f"goal search: one candidate's score ({trials} trials x {cfg['duration_s']:g} s "
        f"and 5 short runs) in {wall:.1f} s on {jobs} workers"
    )


def print_calibration(calibration: dict, cfg: dict, jobs: int) -> None:
    """Row 9: body evaluations per minute with each physics step (nothing if skipped)."""
    if not calibration:
        return
    runs = run_list(cfg)
    sim_s = sum(run_duration_s(cfg, w) for _, w in runs)
    rates = ", ".join(f"{step.value} step {v:.1f}" for step, v in calibration.items())
    print(
        f"calibration: body evaluations per minute on {jobs} workers "
        f"(a body: {len(runs)} runs, {sim_s:g} "
        f"sim s after their settles): {rates}"
    )


def print_campaign(camp: dict, sizes: list[int], duration_s: float) -> None:
    """Row 8: each campaign size's wall time with --jobs 1 and 2, and the speed-up."""
    for n in sizes:
        for comp in Composition:
            one, two = camp[(n, comp, 1)], camp[(n, comp, 2)]
            print(
                f"campaign of {n} x {duration_s:g} s trials, {comp.value}: --jobs 1 "
                f"{one:.1f} s, --jobs 2 {two:.1f} s, speed-up {one / two:.2f}"
            )


# row -> (its label in the table, what it measures): the one list of the bench's rows
ROWS = {
    "1": ("stepSimulation alone", "the time inside stepSimulation during a run of the "
          "Python-step core, where the forces are computed outside it: the engine's floor "
          "(that run is timed per call and not used for row 2p)"),
    "2": ("bare physics core (native step)", "HopperSimulator: springs, Eqs. 2-7, tip sampling"),
    "2p": ("bare physics core (Python step)", "the reference; bit-identical trajectories"),
    "3": ("sim node + constant controller", "lockstep, no recorder (the sim node's own cost)"),
    "4": ("full graph: sim + ASM + recorder", "the full lockstep graph, separate processes"),
    "4l": ("the same, --streams lean", "no viewer topics, the tip at the control rate"),
    "4c": ("the same nodes composed, one process", "--composition composed; the same bag"),
    "4cl": ("composed, --streams lean", "composed, lean streams"),
    "5": ("control-loop round trip", "reading out -> command in, median and p99"),
    "6": ("recorder", "messages and MB recorded per wall second, expected vs recorded counts"),
    "7": ("peak RSS", "of each node"),
    "8": ("campaign scaling", "wall time of N short trials with --jobs 1 and --jobs 2, "
          "composed and as processes"),
    "9": ("calibration throughput", "body evaluations per minute: the runs hopper-calibrate "
          "makes of one body (config/calibration.yaml) on --calibration-jobs workers, with "
          "each physics step"),
    "10": ("goal-search throughput", "the wall time of one candidate's score "
           "(hopper-goal-search: the statements' probes, the proxies and the reduced sweep, "
           "the sigmas x the tuning seeds x 250 s) of the robot.yaml body on --goal-jobs "
           "workers"),
    "11": ("the paper's campaign against its floor", "run_demo's noise sweep (--sweep-sigmas "
           "x --sweep-trials x --sweep-duration, --sweep-jobs), right after the bare core: "
           "campaign / floor, floor = sim s / (jobs x row 2 before and after it), and the "
           "shares of its worker time by phase (bench/sweep.py)"),
}  # fmt: skip
_COMPOSED = Composition.COMPOSED
GRAPH_RUNS = {  # row -> bench_graph's arguments
    "3": {"controller": "constant", "record": False},
    "4": {"controller": "asm", "record": True},
    "4l": {"controller": "asm", "record": True, "lean": True},
    "4c": {"controller": "asm", "record": True, "composition": _COMPOSED},
    "4cl": {"controller": "asm", "record": True, "lean": True, "composition": _COMPOSED},
}
RECORDED = ("4", "4l", "4c", "4cl")  # the rows with a recorder


def print_table(floor: float, core: float, py_core: float, graphs: dict) -> None:
    rows = [
        *((f"{k} {ROWS[k][0]}", rtf) for k, rtf in (("1", floor), ("2", core), ("2p", py_core))),
        *((f"{k} {ROWS[k][0]}", graphs[k]["rtf"]) for k in GRAPH_RUNS),
    ]
    print(f"\n{'path':42s} {'real-time factor':>16s}")
    for name, rtf in rows:
        print(f"{name:42s} {rtf:16.2f}")
    ratios = ", ".join(f"{k}/2 = {graphs[k]['core_ratio']:.2f}" for k in RECORDED)
    cores = [r["core_rtf"] for r in graphs.values()]
    shares = ", ".join(f"{k} {graphs[k]['physics_share']:.2f}" for k in GRAPH_RUNS)
    print(
        f"\nratios: 2/1 = {core / floor:.2f}, 2/2p = {core / py_core:.2f}, {ratios}, "
        f"3/2 = {graphs['3']['core_ratio']:.2f}\n"
        f"(a graph row: the median of its runs, each against the core just before and "
        f"after it, the core's medians {min(cores):.1f}-{max(cores):.1f}x)\n"
        f"physics share of each graph's wall time (physics s / wall s within a run): "
        f"{shares}"
    )


def print_graphs(graphs: dict) -> None:
    """Where each graph's wall time went, the recorders' rates and losses, memory."""
    for key, r in graphs.items():
        ph, pub, wait = r["split"]
        print(
            f"{ROWS[key][0]}: sim node wall split physics {ph:.2f} s / publishing "
            f"{pub:.2f} s / waiting {wait:.2f} s; round trip median {r['rt_median_ms']:.2f} ms, "
            f"p99 {r['rt_p99_ms']:.2f} ms"
        )
    for key in RECORDED:
        r = graphs[key]
        print(
            f"recorder ({key}): {r['msgs_per_s']:.0f} messages/s, {r['mb_per_s']:.2f} MB/s "
            f"sustained; dropped vs expected: {r['dropped'] or 'none'}"
        )
    for key in ("4", "4c"):
        rss = ", ".join(f"{k} {v / 1024:.0f}" for k, v in graphs[key]["rss_kb"].items())
        print(f"peak RSS (MB), {key}: {rss}")


if __name__ == "__main__":
    raise SystemExit(main())
