"""Watching run_demo.py and its node processes from a test (through /proc, by pid)."""

from __future__ import annotations

import ast
import os
import re
import signal
import subprocess
import sys
from pathlib import Path

from conftest import REPO, wait_for

from hopper_sim.common.contract import COMPOSED_PROCESS, Composition

DEMO = [sys.executable, str(REPO / "run_demo.py")]


def children(pid: int) -> set[int]:
    """Child processes of ``pid``, started from any of its threads."""
    out = set()
    for task in Path(f"/proc/{pid}/task").glob("*"):
        try:
            out |= {int(x) for x in (task / "children").read_text().split()}
        except OSError:
            pass
    return out


def descendants(pid: int) -> set[int]:
    out, todo = set(), [pid]
    while todo:
        for c in children(todo.pop()):
            if c not in out:
                out.add(c)
                todo.append(c)
    return out


def alive(pid: int) -> bool:
    """Running, i.e. present and not a zombie (state is the field after the name)."""
    try:
        stat = Path(f"/proc/{pid}/stat").read_text()
    except OSError:
        return False
    return stat.rsplit(")", 1)[1].split()[0] != "Z"


def recorded_readings(run: Path) -> int:
    """GoalDistance messages in the flushed part of a bag still being written."""
    from hopper_sim.common import contract
    from hopper_sim.recording.bag_reader import BagError, ReadReport, read_bag

    try:
        return sum(m.topic.name == contract.GOAL_DISTANCE for m in read_bag(run, ReadReport()))
    except (BagError, OSError):
        return 0


# the processes of one trial's graph, and the one whose log says the trial started
GRAPH_PROCESSES = {
    Composition.PROCESSES.value: (3, "sim"),
    Composition.COMPOSED.value: (1, COMPOSED_PROCESS),
}


def exit_codes(stdout: str) -> dict[str, int]:
    """The graph's exit codes from run_demo's summary line ("exit codes {...}")."""
    return ast.literal_eval(re.search(r"exit codes (\{.*\})", stdout).group(1))


def start_demo_trial(
    run: Path, duration_s: float = 250.0, composition: str = "processes"
) -> subprocess.Popen:
    """Start ``run_demo.py`` for one trial; return once its simulator has started and the
    recorder has flushed a chunk holding a reading (so a stop now has data to keep)."""
    demo = subprocess.Popen(
        [*DEMO, "--duration", str(duration_s), "--bag", str(run), "--composition", composition],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    n_processes, clock = GRAPH_PROCESSES[composition]
    sim_log = run / "logs" / f"{clock}.log"
    try:
        wait_for(
            lambda: sim_log.exists() and "starting trial" in sim_log.read_text(),
            90,
            "the trial to start",
        )
        wait_for(lambda: len(children(demo.pid)) == n_processes, 10, f"{n_processes} processes")
        wait_for(lambda: recorded_readings(run) > 0, 30, "a recorded reading", poll_s=0.2)
    except BaseException:
        finish(demo)
        raise
    return demo


def finish(proc: subprocess.Popen, timeout_s: float = 30.0) -> tuple[str, str]:
    """Wait for ``proc``; if it does not end by the deadline, kill it and every process
    it started (by pid: its node processes live in their own sessions)."""
    try:
        return proc.communicate(timeout=timeout_s)
    finally:
        if proc.poll() is None:
            family = descendants(proc.pid)
            proc.kill()
            proc.wait()
            for pid in family:
                try:
                    os.kill(pid, signal.SIGKILL)
                except ProcessLookupError:
                    pass


def run_to_end(spec, during=None):
    """Run the trial graph of ``spec`` (a TrialSpec) until the simulator ends it, stopping
    every node whatever happens; ``during()`` runs while the trial does. Asserts the trial
    finished; returns (each node's exit code, what ``during`` returned)."""
    from hopper_sim.common.contract import Outcome, Status
    from hopper_sim.launch.trial_runner import TrialGraph

    trial = TrialGraph(spec)
    seen = None
    try:
        trial.start()
        seen = during() if during else None
        assert trial.wait() == Outcome(Status.FINISHED)
    finally:
        codes = trial.stop()
    return codes, seen
