"""Instructions per simulated second, counted by callgrind: the bench's graph-to-core
comparison without the VM's speed in it.

    hopper-bench --instructions [--instructions-runs 2,8]

This VM's speed wanders by up to ~2x between runs seconds apart and by ~3-5x between
days: more than the margins the timed benchmark's ratios are read against (0.85 of the
core for the composed graph). Valgrind's callgrind counts the instructions a process
executes: the same count for the same binary and input, whatever else the machine is
doing. Each path runs twice under callgrind, a short and a long trial of the same seed;
(long - short) / (sim s long - sim s short) is its instructions per sim second, without
its start (imports, nodes, the quasi-static settle: ~6 sim s of physics) and its stop.

Rows (instructions per sim second):

- the bare core (native step) replaying the composed graph's own commands, and inside
  it PyBullet's ``stepSimulation`` (the engine with the plugin's forces of Eqs. 2-7) and
  the plugin alone (its state requests and forces);
- the full composed graph (simulator, ASM, recorder in one process, every stream), the
  bag writer included (it is in that process or its child; children are counted too).

Instructions are not seconds (the engine's vector arithmetic and Python's interpreter
retire at different rates), so this is a second reading beside the timed rows, not a
replacement: what the graph adds to the core's work, counted.

What the graph's count holds beside its trial's work: its work paced by the clock (an
executor round every 0.25 s of wall time, timers), which comes ~50x as often per sim
second under callgrind's slow-down: two 8 s runs of the same graph took 47.4 and 63.8 s
under callgrind and counted 8,042 and 8,097 M instructions (~3.4 M a wall second). So
the graph's count is an upper bound; the core has no such work.

memcpy: glibc copies above 2 KiB with ``rep movsb``, which callgrind counts once per
byte (a 30 KiB copy: ~33,000 instructions, ~5,000 as vector moves; measured here), and
PyBullet copies its 30 KiB actual-state struct for every state request (the plugin makes
one a physics step). Counted that way the plugin would look ~4x what it is; the runs
set ``glibc.cpu.x86_rep_movsb_threshold`` high, so the copies are vector moves.
"""

from __future__ import annotations

import json
import re
import shutil
import subprocess
import sys
import tempfile
from dataclasses import astuple, dataclass
from pathlib import Path

import yaml

from hopper_sim.bench.core_runs import applied_omegas, bench_core
from hopper_sim.body.native_step import POSTFIX, PhysicsStep
from hopper_sim.common.contract import Composition, Status
from hopper_sim.common.run_layout import sim_timing_path
from hopper_sim.launch.trial_runner import TrialGraph, TrialSpec

TOOLS = ("valgrind", "callgrind_annotate")  # Debian's valgrind package has both
NO_REP_MOVSB = "GLIBC_TUNABLES=glibc.cpu.x86_rep_movsb_threshold=4294967295"
STEP_FN = "pybullet_stepSimulation"  # PyBullet's Python entry into its step
PLUGIN_FN = "preTickPluginCallback" + POSTFIX  # the native step's forces
DEFAULT_RUNS_S = (2.0, 8.0)  # sim s of the short and the long run of each path


@dataclass(frozen=True)
class Counts:
    """Instructions of one run: all of it, inside ``stepSimulation``, inside the plugin."""

    total: int
    step: int
    plugin: int

    def __sub__(self, other: Counts) -> Counts:
        return Counts(self.total - other.total, self.step - other.step, self.plugin - other.plugin)


def missing_tools() -> list[str]:
    return [t for t in TOOLS if shutil.which(t) is None]


def callgrind_prefix(out_dir: Path) -> list[str]:
    """The command that runs a program (and its children) under callgrind, one output
    file per process in ``out_dir``."""
    return [
        "env", NO_REP_MOVSB, "valgrind", "--tool=callgrind", "--trace-children=yes",
        f"--callgrind-out-file={out_dir}/callgrind.%p.out",
    ]  # fmt: skip


def _inclusive(annotated: str, function: str) -> int:
    """``function``'s inclusive count in ``callgrind_annotate --inclusive=yes`` output
    (0 where it never ran)."""
    rx = re.compile(rf"^\s*([\d,]+) \(\s*[\d.]+%\)\s+\S*:{re.escape(function)} \[", re.M)
    found = rx.search(annotated)
    return int(found.group(1).replace(",", "")) if found else 0


def read_counts(out_dir: Path) -> Counts:
    """The counts of every process that wrote a callgrind file into ``out_dir``, summed."""
    files = sorted(out_dir.glob("callgrind.*.out"))
    if not files:
        raise RuntimeError(f"{out_dir}: no callgrind output (did the process end normally?)")
    total = step = plugin = 0
    for f in files:
        text = subprocess.run(
            ["callgrind_annotate", "--inclusive=yes", "--threshold=100", str(f)],
            check=True, capture_output=True, text=True,
        ).stdout  # fmt: skip
        totals = re.search(r"^([\d,]+) \(100\.0%\)\s+PROGRAM TOTALS", text, re.M)
        total += int(totals.group(1).replace(",", "")) if totals else 0
        step += _inclusive(text, STEP_FN)
        plugin += _inclusive(text, PLUGIN_FN)
    return Counts(total, step, plugin)


def count_graph(duration_s: float, tmp: Path) -> tuple[Counts, list[float], float]:
    """A composed, recorded ASM trial of ``duration_s`` sim s under callgrind: its counts,
    the omegas its simulator applied and the trial's wall s (under callgrind)."""
    out = tmp / f"graph_{duration_s:g}_callgrind"
    out.mkdir(parents=True)
    run_dir = tmp / f"graph_{duration_s:g}"
    trial = TrialGraph(
        TrialSpec(
            run_dir=run_dir,
            overrides={"sim": {"duration_s": duration_s}},
            composition=Composition.COMPOSED,
            prefix=tuple(callgrind_prefix(out)),
        )
    )
    try:
        trial.start()
        outcome = trial.wait()
    finally:
        trial.stop()
    if outcome.status is not Status.FINISHED:
        raise RuntimeError(f"the trial under callgrind ended {outcome}: see {run_dir}/logs")
    timing = yaml.safe_load(sim_timing_path(run_dir).read_text())
    return read_counts(out), applied_omegas(run_dir), timing["trial_wall_s"]


def count_core(duration_s: float, omegas: list[float], tmp: Path) -> Counts:
    """The bare native core over ``duration_s`` sim s, holding ``omegas`` (rad/s, one a
    control period), under callgrind."""
    out = tmp / f"core_{duration_s:g}_callgrind"
    out.mkdir(parents=True)
    commands = out / "omegas.json"
    commands.write_text(json.dumps(omegas))
    cmd = [*callgrind_prefix(out), sys.executable, "-m", __name__, str(duration_s), str(commands)]
    subprocess.run(cmd, check=True, capture_output=True)
    return read_counts(out)


def bench_instructions(runs_s: tuple[float, float] = DEFAULT_RUNS_S) -> dict:
    """Instructions per sim second of the composed graph and of the core on its commands
    (``runs_s``: the short and the long run's sim s): {"graph": Counts, "core": Counts,
    "graph_wall_s": the two graph runs' wall s under callgrind}."""
    short, long = runs_s
    with tempfile.TemporaryDirectory(prefix="hopper-instructions-") as tmp:
        tmp = Path(tmp)
        graph_long, omegas, wall_long = count_graph(long, tmp)
        graph_short, _, wall_short = count_graph(short, tmp)
        core_long = count_core(long, omegas, tmp)
        core_short = count_core(short, omegas, tmp)
    return {"graph": per_sim_s(graph_short, graph_long, short, long),
            "core": per_sim_s(core_short, core_long, short, long),
            "graph_wall_s": (wall_short, wall_long)}  # fmt: skip


def per_sim_s(short: Counts, long: Counts, short_s: float, long_s: float) -> Counts:
    """Instructions per sim second from a short and a long run: their difference over the
    difference in sim time (what both spend starting and stopping cancels)."""
    if long_s <= short_s:
        raise ValueError(f"a long run of {long_s:g} s is not longer than the short ({short_s:g} s)")
    return Counts(*(round(v / (long_s - short_s)) for v in astuple(long - short)))


def print_instructions(rows: dict, runs_s: tuple[float, float]) -> None:
    core, graph = rows["core"], rows["graph"]
    engine = core.step - core.plugin
    short, long = runs_s
    print(f"instructions per sim second (callgrind, runs of {short:g} and {long:g} sim s):")
    for label, value in (
        ("stepSimulation's engine (without the plugin's forces)", engine),
        ("the plugin's forces (Eqs. 2-7, its state requests)", core.plugin),
        ("bare physics core (native step), on the graph's commands", core.total),
        ("full graph composed, every stream", graph.total),
    ):
        print(f"  {label:<58} {value / 1e6:8.1f} M")
    print(
        f"ratios: 4c/2 = {core.total / graph.total:.3f} (the composed graph's speed as a share "
        f"of the core's, were instructions seconds); 1/2 = {engine / core.total:.3f}; "
        f"stepSimulation's share: core {core.step / core.total:.3f}, "
        f"graph {graph.step / graph.total:.3f}"
    )
    walls = " and ".join(f"{w:.1f}" for w in rows["graph_wall_s"])
    print(
        f"the graph's trials took {walls} s of wall time under callgrind: its work paced by "
        "the clock (executor rounds, timers) grows with that, ~50x what it is at full "
        "speed, so its count is an upper bound (the core's has no such work)"
    )


def _core_worker(argv: list[str]) -> None:
    """Run under callgrind by ``count_core``: DURATION_S OMEGAS_JSON."""
    omegas = json.loads(Path(argv[1]).read_text())
    bench_core(float(argv[0]), PhysicsStep.NATIVE, omegas=omegas)


if __name__ == "__main__":
    _core_worker(sys.argv[1:])
