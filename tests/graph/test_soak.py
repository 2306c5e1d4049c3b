"""Long fault runs (marker ``slow``): repeated cold starts and stops, the recorder killed
at random times, and a long trial's memory. ``make test`` runs the first two at smoke
length (their assertions, a few cycles) and leaves the memory run (marker ``soak``) out;
``make soak`` runs all three at length."""

from __future__ import annotations

import os
import random
import re
import signal
import statistics
import sys
import time
from pathlib import Path

import pytest
from conftest import wait_for
from ros_helpers import participant_waits

from hopper_sim.analysis.trials import load_trial
from hopper_sim.common import contract
from hopper_sim.common.contract import Outcome, Status
from hopper_sim.launch.trial_runner import TrialGraph, TrialSpec, node_params
from hopper_sim.recording.bag_reader import ReadReport, read_bag
from hopper_sim.recording.bag_recover import recover
from hopper_sim.recording.playback import PlayOptions
from hopper_sim.recording.playback import load as replay_load

# tip samples per control period, from the sim node's own YAML (tip_rate_hz * 0.05 s)
TIPS_PER_PERIOD = round(node_params("sim")["tip_rate_hz"] * node_params("sim")["control_dt_s"])

pytestmark = pytest.mark.slow
# The knobs may make a soak longer, never vacuous: at least 2 cycles and 1 kill. The
# defaults are smoke length, to keep the whole suite inside CI's budget on its 2 cores
# (measured here: a cold-start cycle 5.6 s, a kill 6 s, the memory run 87 s; with 12
# cycles and 5 kills the three were 185 s of a 12.2 min suite, and CI's machine has run
# the suite up to 1.8x slower); `make soak` runs 100 cycles and 30 kills.
CYCLES = max(2, int(os.environ.get("HOPPER_SOAK_CYCLES", 4)))
KILLS = max(1, int(os.environ.get("HOPPER_SOAK_KILLS", 2)))
DURATION_S = 1.0
# pytest-timeout's limit grows with the knobs (a cycle takes ~6 s, a kill ~7 s here), so a
# long soak is not cut off by the suite's 600 s; a hung cycle still ends the test.
CYCLES_TIMEOUT = pytest.mark.timeout(max(600, 30 * CYCLES))
KILLS_TIMEOUT = pytest.mark.timeout(max(600, 40 * KILLS))


def shm_files() -> set[str]:
    return {p.name for p in Path("/dev/shm").iterdir()}


def report(line: str) -> None:
    print(line, file=sys.__stdout__, flush=True)  # shown even when pytest captures output


@CYCLES_TIMEOUT
def test_cold_starts_lose_nothing_and_leave_nothing(tmp_path):
    steps = round(DURATION_S / 0.05)
    shm_before = shm_files()
    to_first_step = []
    for i in range(CYCLES):
        run = tmp_path / f"c{i}"
        trial = TrialGraph(TrialSpec(run_dir=run, overrides={"sim": {"duration_s": DURATION_S}}))
        t0 = time.time()
        try:
            trial.start()
            assert trial.wait() == Outcome(Status.FINISHED), i
        finally:
            codes = trial.stop()
        tails = {n.name: n.log_tail(40) for n in trial.graph.nodes if codes.get(n.name)}
        assert set(codes.values()) == {0}, (i, codes, tails)
        assert not trial.graph.alive()
        log = (run / "logs" / "sim.log").read_text()
        started = float(re.search(r"\[(\d+\.\d+)\] \[hopper_sim\]: starting trial", log).group(1))
        to_first_step.append(started - t0)
        counts = {}
        for m in read_bag(run):
            counts[m.topic.name] = counts.get(m.topic.name, 0) + 1
        # nothing the controller or the recorder needed was lost before matching
        assert counts[contract.GOAL_DISTANCE] == steps + 1, (i, counts)
        assert counts[contract.ASM_STATE] >= steps and counts[contract.ROTOR_COMMAND] >= steps
        assert counts[contract.TIP_STATE] == steps * TIPS_PER_PERIOD, (i, counts)
    leaked = shm_files() - shm_before
    assert len(leaked) <= 2, sorted(leaked)  # Fast DDS may keep one port segment around
    report(
        f"\n{CYCLES} cold starts: time to first control step median "
        f"{statistics.median(to_first_step):.2f} s, max {max(to_first_step):.2f} s; "
        f"/dev/shm files new after all: {len(leaked)}"
    )


@KILLS_TIMEOUT
def test_recorder_killed_at_random_times_keeps_all_older_than_the_flush(tmp_path):
    """SIGKILL of the recorder at a random time, KILLS times: every reading the test
    participant had 1.3 s (one flush period and a margin) before the kill is in the bag;
    the bag recovers, and replay and analysis read the recovered bag."""
    from ros_helpers import TestParticipant

    from hopper_interfaces_msgs.msg import GoalDistance
    from hopper_sim.ros import qos

    rng = random.Random(4)
    recovered_total = 0
    for i in range(KILLS):
        run = tmp_path / f"k{i}"
        waits = participant_waits(contract.GOAL_DISTANCE)
        trial = TrialGraph(
            TrialSpec(
                run_dir=run,
                overrides={"sim": {"duration_s": 120.0, **waits}},
            )
        )
        part = TestParticipant(trial.domain_id)
        try:
            got = part.collect(GoalDistance, contract.GOAL_DISTANCE, qos.CONTROL, raw=True)
            trial.start()
            recorder = next(n for n in trial.graph.nodes if n.name == "recorder")
            wait_for(lambda got=got: len(got) > 0, 90, "the first reading")
            cut_at = time.monotonic() + rng.uniform(0.5, 5.0)
            wait_for(lambda cut_at=cut_at: time.monotonic() >= cut_at, 10, "the random cut")
            seen = [bytes(d) for d in got]
            wait_for(lambda cut_at=cut_at: time.monotonic() >= cut_at + 1.3, 10, "a flush")
            os.kill(recorder.pid, signal.SIGKILL)
            wait_for(lambda r=recorder: r.returncode() is not None, 10, "the recorder to die")
        finally:
            trial.stop()
            part.close()
        rep_ = ReadReport()
        in_bag = {
            bytes(m.data) for m in read_bag(run, rep_) if m.topic.name == contract.GOAL_DISTANCE
        }
        assert not rep_.complete, i
        lost = [k for k, d in enumerate(seen) if d not in in_bag]
        assert not lost, f"kill {i}: {len(lost)} of {len(seen)} readings lost"
        out = run.parent / f"k{i}_recovered"
        recovered_total += recover(run, out).messages
        assert load_trial(out).report.complete
        opts = PlayOptions(topics=(contract.GOAL_DISTANCE,), clock_hz=100.0)  # no recorded /clock
        msgs, rr = replay_load(out, opts)
        assert rr.complete and len(msgs) >= len(seen)
    report(
        f"\n{KILLS} recorder SIGKILLs at random times: {KILLS} bags recovered "
        f"({recovered_total} messages), 0 readings lost beyond the flush interval"
    )


def rss_bytes(pid: int) -> int:
    status = Path(f"/proc/{pid}/status").read_text()
    return int(re.search(r"VmRSS:\s+(\d+) kB", status).group(1)) * 1024


# Memory a composed lean trial may gain per sim second once warm: before the metrics'
# basins and the round trips were bounded it gained ~4.4 kB (measured: 186.7 -> 199.8 MB
# over 3000 s); what remains is the bag's chunk index, a few bytes a chunk.
GROWTH_B_PER_SIM_S = 1000.0
WARM_S, SPAN_S = 200.0, 1500.0  # sim seconds


@pytest.mark.soak
def test_a_long_lean_trial_keeps_its_memory_flat(tmp_path):
    """A composed lean trial (the campaigns' kind): its process's resident memory over
    SPAN_S sim seconds after WARM_S grows by less than GROWTH_B_PER_SIM_S a sim second."""
    from ros_helpers import TestParticipant

    from hopper_interfaces_msgs.msg import TrialStatus
    from hopper_sim.common.contract import Composition
    from hopper_sim.launch.overrides import LEAN_STREAMS, ROLES, read_overrides
    from hopper_sim.ros import qos

    overrides: dict[str, dict] = {role: {} for role in ROLES}
    read_overrides(LEAN_STREAMS, overrides)
    overrides["sim"]["duration_s"] = 100_000.0  # stopped after the span
    trial = TrialGraph(
        TrialSpec(run_dir=tmp_path / "long", overrides=overrides, composition=Composition.COMPOSED)
    )
    part = TestParticipant(trial.domain_id)
    sim_s = [0.0]  # the newest TrialStatus's sim time

    def on_status(msg):
        sim_s[0] = msg.sim_time_s

    part.node.create_subscription(TrialStatus, contract.TRIAL_STATUS, on_status, qos.CONTROL)
    try:
        trial.start()
        (proc,) = trial.graph.nodes
        wait_for(lambda: sim_s[0] >= WARM_S, 180, f"{WARM_S} s of sim time")
        t0, rss0 = sim_s[0], rss_bytes(proc.pid)
        wait_for(lambda: sim_s[0] >= t0 + SPAN_S, 300, f"{SPAN_S} s more", poll_s=0.2)
        t1, rss1 = sim_s[0], rss_bytes(proc.pid)
        assert proc.returncode() is None, proc.log_tail()
    finally:
        trial.stop()
        part.close()
    growth = (rss1 - rss0) / (t1 - t0)
    report(
        f"\nlong lean composed trial: {rss0 / 2**20:.1f} -> {rss1 / 2**20:.1f} MB over "
        f"{t1 - t0:.0f} sim s ({growth:.0f} B per sim s)"
    )
    assert growth < GROWTH_B_PER_SIM_S
