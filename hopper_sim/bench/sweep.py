"""The bench's row 11: the paper's campaign through ``run_demo`` against its physics
floor, measured in the run that measures the bare core, and where its time went.

The campaign is the command a user runs (``run_demo --experiment noise-sweep ... --jobs
N``, started here as a process of its own and timed from outside: its start, its
workers, its trials, its analysis and its exit). Its floor is the physics alone:
``total sim s / (jobs x the bare core's real-time factor)``, the core measured just
before and just after it (this VM's speed wanders 2-3x between days, so a campaign's
minutes say nothing; ``campaign / floor`` of one run does). Beside it, the campaign
against its trials' own physics time (``own_physics``), from the same minutes.

The breakdown is read from what the campaign wrote: each trial's ``phases_s`` in its
``outcome.yaml`` (``launch.campaign``: the worker's start, the graph's start-up and
discovery, the settle, the trial loop, the close, the bag check, the summary, Fig. 8, the
campaign's bookkeeping) and ``run_demo``'s marks (``campaign_timing.yaml``: its start,
the analysis at the end). Each is a share of the campaign's worker time, ``jobs x wall``:
a trial's phase occupies one worker, the serial parts (run_demo's start, the analysis,
the exit) all of them; what no phase accounts for is ``idle`` (a worker waiting: for the
last trial of the other, for its next request), so the shares sum to 1.
"""

from __future__ import annotations

import subprocess
import sys
import time
from collections import Counter
from pathlib import Path

import yaml

from hopper_sim.common.run_layout import (
    CAMPAIGN_TIMING_FILE,
    LOGS_DIR,
    OUTCOME_FILE,
    SIM_TIMING_FILE,
)

# The bare core's runs around the campaign, sim s each (~6-10 s of wall time here). Why
# this long: the core's speed wanders within seconds on this VM (11.4-21.1x over five
# 30 s runs in one process, back to back), and a 30 s run before the campaign and one
# after it came out 1.4x apart in one bench.
CORE_SIM_S = 120.0
# Untimed, before the first of them: a fresh process's first core run was its slowest in
# two benches of three (12.2 and 12.3x against 16.9 and 20.9x after the campaign).
WARM_UP_SIM_S = 30.0
# phases_s key -> its label, in the order printed
PHASES = {
    "trial_loop_s": "trial loop",
    "startup_s": "start-up and discovery",
    "settle_s": "settle",
    "close_s": "close",
    "check_s": "bag check",
    "summary_s": "summary",
    "figure_s": "Fig. 8",
    "worker_start_s": "worker start",
    "campaign_s": "campaign bookkeeping",
}


def run_sweep(out: Path, sigmas, trials: int, duration_s: float, jobs: int) -> dict:
    """Run the campaign into ``out`` through ``run_demo`` (composed, its default): its
    wall time (s), its outcomes and its marks."""
    cmd = [
        sys.executable, "-m", "hopper_sim.launch.demo", "--experiment", "noise-sweep",
        "--sigmas", ",".join(f"{s:g}" for s in sigmas), "--trials", str(trials),
        "--duration", f"{duration_s:g}", "--jobs", str(jobs), "--out", str(out), "--quiet",
    ]  # fmt: skip
    t0 = time.monotonic()
    proc = subprocess.run(cmd, capture_output=True, text=True)
    t1 = time.monotonic()
    if proc.returncode != 0:
        raise RuntimeError(f"the campaign failed (exit {proc.returncode}):\n{proc.stderr}")
    outcomes = [yaml.safe_load(p.read_text()) for p in sorted(out.glob(f"*/{OUTCOME_FILE}"))]
    timings = [
        yaml.safe_load(p.read_text()) for p in sorted(out.glob(f"*/{LOGS_DIR}/{SIM_TIMING_FILE}"))
    ]
    return {
        "started_s": t0,
        "ended_s": t1,
        "wall_s": t1 - t0,
        "jobs": jobs,
        "sim_s": len(sigmas) * trials * duration_s,
        "outcomes": outcomes,
        "physics_s": [t["physics_s"] for t in timings],  # each trial's, as its simulator timed it
        "marks": yaml.safe_load((out / CAMPAIGN_TIMING_FILE).read_text()),
        "stdout": proc.stdout,
    }


def breakdown(run: dict) -> dict[str, float]:
    """The shares of the campaign's worker time (label -> share), summing to 1."""
    wall, jobs, marks = run["wall_s"], run["jobs"], run["marks"]
    slots = jobs * wall
    shares = {}
    for key, label in PHASES.items():
        shares[label] = sum(o.get("phases_s", {}).get(key, 0.0) for o in run["outcomes"]) / slots
    serial = {  # every worker waits through these
        "run_demo's start": marks["started_at_s"] - run["started_s"],
        "analysis at the end": marks["analysed_at_s"] - marks["trials_done_at_s"],
        "exit": run["ended_s"] - marks["analysed_at_s"],
    }
    shares |= {label: s / wall for label, s in serial.items()}
    shares["idle"] = 1.0 - sum(shares.values())
    return shares


def own_physics(run: dict) -> str:
    """The campaign against its trials' own physics time, timed by their simulators as
    they ran (the stepping and the state reads of ``HopperSimulator.advance``, what the
    bare core times too, but its readings): the same moments as the campaign, so the
    VM's drift between the core's runs and the campaign is not in it."""
    n, jobs, total = len(run["physics_s"]), run["jobs"], sum(run["physics_s"])
    loops = sum(o.get("phases_s", {}).get("trial_loop_s", 0.0) for o in run["outcomes"])
    return (
        f"  its trials' own physics time ({n} trials, their simulators' physics_s): "
        f"{total:.1f} s / {jobs} = {total / jobs:.1f} s; campaign / it = "
        f"{run['wall_s'] * jobs / total:.2f}; the trial loops / it = {loops / total:.2f}"
    )


def per_trial(run: dict) -> str:
    """Each phase's mean wall s over the trials that had it (the worker's start: over the
    workers)."""
    parts = []
    for key, label in PHASES.items():
        values = [o["phases_s"][key] for o in run["outcomes"] if key in o.get("phases_s", {})]
        if values:
            parts.append(f"{label} {sum(values) / len(values):.2f}")
    return ", ".join(parts)


def print_sweep(run: dict, cores: tuple[float, float]) -> None:
    """Row 11: ``campaign / floor`` and the breakdown."""
    n, jobs, wall = len(run["outcomes"]), run["jobs"], run["wall_s"]
    core = sum(cores) / len(cores)
    floor = run["sim_s"] / (jobs * core)
    shares = breakdown(run)
    checks = Counter(o.get("bag_check", "not checked") for o in run["outcomes"])
    live = sum("summary" in o for o in run["outcomes"])
    print(
        f"\nthe paper's campaign, {n} trials ({run['sim_s']:g} sim s), --jobs {jobs}, through "
        f"run_demo: {wall:.1f} s; its physics floor {run['sim_s']:g} / ({jobs} x "
        f"{core:.2f}) = {floor:.1f} s (the bare core {cores[0]:.2f}x before it, "
        f"{cores[1]:.2f}x after it)\n"
        f"campaign / floor = {wall / floor:.2f}\n"
        f"  shares of its wall time on its workers ({jobs} x {wall:.1f} s): "
        + ", ".join(f"{label} {share:.3f}" for label, share in shares.items())
        + f"; sum {sum(shares.values()):.2f}\n"
        f"  a trial's phases, mean s: {per_trial(run)}\n"
        f"  the physics floor is {floor / wall:.3f} of it (inside the trial loop's share)\n"
        f"{own_physics(run)}\n"
        f"  bag check: {', '.join(f'{k} {v}' for k, v in sorted(checks.items()))}; "
        f"summaries read as the trials ended: {live} of {n}"
    )
