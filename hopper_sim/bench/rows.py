"""The bench's rows (``hopper-bench``, ``bench.bench``): what each measures (``ROWS``,
the one list) and the runs that measure them, each returning its figures for
``bench.report`` to print."""

from __future__ import annotations

import re
import statistics
import tempfile
import threading
import time
from pathlib import Path

import yaml

from hopper_sim.bench import sweep
from hopper_sim.bench.core_runs import applied_omegas, bench_core
from hopper_sim.body.native_step import PhysicsStep
from hopper_sim.body.robot_params import load_robot_params
from hopper_sim.common.contract import Composition
from hopper_sim.common.run_layout import sim_timing_path
from hopper_sim.launch.campaign import noise_sweep_jobs, run_campaign
from hopper_sim.launch.overrides import lean_overrides
from hopper_sim.launch.trial_runner import TrialGraph, TrialSpec, node_params
from hopper_sim.launch.workers import worker_pool
from hopper_sim.recording.bag_check import check
from hopper_sim.recording.bag_reader import read_bag
from hopper_sim.science.calibration.body import variant
from hopper_sim.science.calibration.statements import run_duration_s, run_list
from hopper_sim.science.constant_omega import run_constant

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
           "the sigmas x the tuning seeds x their duration) of the robot.yaml body on --goal-jobs "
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
        out |= recorded_stats(spec, wall)
    return out


def recorded_stats(spec: TrialSpec, wall_s: float) -> dict:
    """What the recorder of a graph row took: its rates per wall second (every message
    and byte of the bag), the losses against what the trial published (``bag_check.check``'s
    counts; a bag it could not count: its verdict), the omegas the simulator applied."""
    n, size = 0, 0
    for m in read_bag(spec.run_dir):
        n += 1
        size += len(m.data)
    result = check(spec.run_dir)
    dropped = {t: want - got for t, (want, got) in result.rows.items() if got < want}
    if not result.rows and result.verdict.failed:
        dropped = {"bag check": str(result)}
    return {
        "omegas": applied_omegas(spec.run_dir),
        "dropped": dropped,
        "msgs_per_s": n / wall_s,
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


def bench_goal_score(jobs: int) -> dict:
    """Row 10: one goal-search candidate's score, timed (a store of its own, so all
    runs): its trials, their sim s and the wall s, on ``jobs`` workers."""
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
    return {"trials": trials, "duration_s": cfg["duration_s"], "wall_s": wall, "jobs": jobs}
