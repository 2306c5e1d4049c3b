"""hopper-demo as a ROS 2 user meets it: a run lands where the user stands, its own
params/*.yaml rerun it exactly, and Ctrl-C ends a trial with 130 and nothing left."""

from __future__ import annotations

import contextlib
import signal
import subprocess

from conftest import wait_for
from process_helpers import DEMO, alive, children, descendants, finish

from hopper_sim.common.contract import ExitCode
from hopper_sim.recording.bag_reader import read_bag


def run_demo(*args: str, cwd) -> subprocess.CompletedProcess:
    return subprocess.run([*DEMO, *args], cwd=cwd, capture_output=True, text=True, timeout=300)


def messages(run) -> list[tuple[str, int, bytes]]:
    return [(m.topic.name, m.log_time_ns, bytes(m.data)) for m in read_bag(run)]


def test_a_runs_own_parameter_files_rerun_it_exactly(tmp_path):
    """A composed 2 s trial from a fresh directory lands in ./bags/trial_<date>_<time>;
    ``--params RUN/params/*.yaml`` reruns it into another directory: every message of
    the new bag (topic, log time, bytes) is the old one's. What differs is the run's
    own: the bag's path and the timing report's in the parameter files, the .mcap's
    name in metadata.yaml."""
    first = run_demo("--duration", "2", "--composition", "composed", "--quiet", cwd=tmp_path)
    assert first.returncode == 0, first.stdout + first.stderr
    (run,) = (tmp_path / "bags").iterdir()
    assert run.name.startswith("trial_") and f"run directory {run} " in first.stdout
    files = sorted(str(p) for p in (run / "params").glob("*.yaml"))
    again = tmp_path / "again"
    second = run_demo("--params", *files, "--bag", str(again), "--composition", "composed",
                      "--quiet", cwd=tmp_path)  # fmt: skip
    assert second.returncode == 0, second.stdout + second.stderr
    old, new = messages(run), messages(again)
    assert len(old) > 700 and new == old
    for path in (run / "params").glob("*.yaml"):
        before = path.read_text().replace(str(run), "<run>")
        assert (again / "params" / path.name).read_text().replace(str(again), "<run>") == before
    names = (run.name + "_0.mcap", again.name + "_0.mcap")
    meta = (run / "metadata.yaml").read_text().replace(*names)
    assert (again / "metadata.yaml").read_text() == meta


def test_ctrl_c_ends_a_trial_with_130_and_leaves_nothing_running(tmp_path):
    """A long trial, SIGINT once its progress line shows it running: 130 (as campaigns
    and every other command), every node process gone, the summary still printed."""
    run = tmp_path / "run"
    demo = subprocess.Popen(
        [*DEMO, "--duration", "250", "--bag", str(run), "--composition", "composed"],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
    )  # fmt: skip
    try:
        wait_for(lambda: demo.stdout.readline().startswith("  t = ") or demo.poll() is not None,
                 120, "the first progress line of a running trial")  # fmt: skip
        family = descendants(demo.pid)
        assert demo.poll() is None and children(demo.pid), "hopper-demo ended by itself"
        demo.send_signal(signal.SIGINT)
        out, err = finish(demo, timeout_s=60)
    finally:
        if demo.poll() is None:  # a failure: killed, with every process it started
            with contextlib.suppress(subprocess.TimeoutExpired):
                finish(demo, 0)
    assert demo.returncode == ExitCode.INTERRUPTED == 130, err
    assert "Traceback" not in err and "hopper: interrupted" in out, out + err
    wait_for(lambda: not any(alive(p) for p in family), 15, "every process of the trial gone")
