"""``hopper-replay`` as ``ros2 bag play``: real replay processes on the test's domain,
a real subscriber in the test process, bags written by the project's own writer (a
trial's topics at the sim's rates, no simulation)."""

from __future__ import annotations

import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from bag_helpers import write_trial_bag
from conftest import REPO, wait_for
from process_helpers import finish
from rclpy.qos import QoSProfile, ReliabilityPolicy

from hopper_interfaces_msgs.msg import GoalDistance
from hopper_sim.common import contract
from hopper_sim.launch.graph import ros_env
from hopper_sim.recording.player import RESUME_SERVICE

REPLAY = "hopper_sim.recording.replay"
BAG_S = 5.0  # the small bag's log time (s)
RELIABLE = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)
GOAL = contract.GOAL_DISTANCE


@pytest.fixture(scope="module")
def bag(tmp_path_factory) -> tuple[Path, dict[str, int]]:
    path = tmp_path_factory.mktemp("replay") / "trial"
    return path, write_trial_bag(path, BAG_S)


def run_replay(graph, args, timeout_s: float = 60.0):
    """Run a replay to its end; (exit code, its log)."""
    proc = graph.start_module(f"replay{len(graph.nodes)}", REPLAY, [str(a) for a in args])
    wait_for(lambda: proc.returncode() is not None, timeout_s, "the replay to end")
    return proc.returncode(), proc.log_tail(50)


def published(log: str) -> tuple[int, int]:
    m = re.search(r"published (\d+) messages on (\d+) topics", log)
    assert m, log
    return int(m.group(1)), int(m.group(2))


def test_it_plays_at_once_with_no_subscriber(bag, graph):
    """As ``ros2 bag play``: no wait for a subscriber, every message sent, exit 0."""
    path, counts = bag
    t0 = time.monotonic()
    code, log = run_replay(graph, [path, "-r", "10"])
    assert code == 0, log
    assert published(log) == (sum(counts.values()), len(counts))
    assert "waiting" not in log
    assert time.monotonic() - t0 < 30


@pytest.mark.parametrize("bag_first", [True, False], ids=["bag-first", "bag-last"])
def test_topics_before_or_after_the_bag(bag, graph, bag_first):
    path, counts = bag
    topics = ["--topics", GOAL, contract.CLOCK]
    args = [path, "-r", "20", *topics] if bag_first else [*topics, path, "-r", "20"]
    code, log = run_replay(graph, args)
    assert code == 0, log
    assert published(log) == (counts[GOAL] + counts[contract.CLOCK], 2)


def test_exclude_topics_and_playback_duration(bag, graph):
    """--exclude-topics drops topics; --start-offset 1 --playback-duration 2 plays the
    log times [t0 + 1, t0 + 3] s: 41 of a 20 Hz topic's readings (both ends)."""
    path, counts = bag
    code, log = run_replay(graph, [path, "-r", "20", "--exclude-topics", contract.TIP_STATE])
    assert code == 0, log
    assert published(log) == (sum(counts.values()) - counts[contract.TIP_STATE], len(counts) - 1)
    args = [path, "-r", "20", "--topics", GOAL, "--start-offset", "1", "--playback-duration", "2"]
    code, log = run_replay(graph, args)
    assert code == 0, log
    assert published(log) == (41, 1)


def test_wait_for_says_so_and_gives_up_at_its_timeout(bag, graph):
    path, _ = bag
    code, log = run_replay(graph, [path, "--wait-for", GOAL, "--wait-timeout", "1"])
    assert code == contract.ExitCode.GRAPH_INCOMPLETE, log
    assert f"waiting for a subscriber on {GOAL} (at most 1 s)" in log, log
    assert "published" not in log


def test_wait_for_holds_the_first_message_until_a_subscriber_comes(bag, graph, ros):
    """Started before any subscriber, it waits (for ever by default), and a subscriber
    that comes later gets every reading: none was sent before it."""
    path, counts = bag
    proc = graph.start_module("replay", REPLAY, [str(path), "-r", "10", "--wait-for", GOAL])
    wait_for(lambda: "(for ever)" in proc.log_tail(), 30, "the waiting line")
    assert proc.returncode() is None, proc.log_tail()
    got = ros.collect(GoalDistance, GOAL, RELIABLE, raw=True)
    wait_for(lambda: proc.returncode() is not None, 60, "the replay to end")
    assert proc.returncode() == 0, proc.log_tail()
    assert len(got) == counts[GOAL]


def test_start_paused_plays_once_resumed(bag, graph, ros):
    from std_srvs.srv import Trigger

    path, counts = bag
    got = ros.collect(GoalDistance, GOAL, RELIABLE, raw=True)
    args = [str(path), "-r", "10", "--topics", GOAL, "-p", "--wait-for", GOAL]
    proc = graph.start_module("replay", REPLAY, args)
    wait_for(lambda: "paused; resume with" in proc.log_tail(), 30, "the paused line")
    assert not got and proc.returncode() is None
    client = ros.node.create_client(Trigger, RESUME_SERVICE)
    assert client.wait_for_service(timeout_sec=20)
    future = client.call_async(Trigger.Request())
    wait_for(future.done, 20, "the resume's answer")
    assert future.result().success
    wait_for(lambda: proc.returncode() is not None, 60, "the replay to end")
    assert proc.returncode() == 0, proc.log_tail()
    assert len(got) == counts[GOAL]


def test_sigint_stops_a_playing_replay_with_130(bag, graph, ros):
    """Ctrl-C in the middle of a replay: exit 130 (128 + SIGINT) within a second, one line
    saying how far it got."""
    path, _ = bag
    got = ros.collect(GoalDistance, GOAL, RELIABLE, raw=True)
    proc = graph.start_module("replay", REPLAY, [str(path), "-r", "0.1", "--wait-for", GOAL])
    wait_for(lambda: len(got) > 0, 30, "a replayed reading")
    os.kill(proc.pid, signal.SIGINT)
    t0 = time.monotonic()
    wait_for(lambda: proc.returncode() is not None, 5, "the replay to stop")
    assert proc.returncode() == contract.ExitCode.INTERRUPTED == 130, proc.log_tail()
    assert time.monotonic() - t0 < 2
    assert re.search(r"stopped by a signal after \d+ messages", proc.log_tail()), proc.log_tail()


# ------------------------------------------------------------ the docs' examples


def docs_replay_lines() -> list[str]:
    """The ``hopper-replay`` lines of docs/recording.md's ```bash blocks."""
    text = (REPO / "docs" / "recording.md").read_text()
    blocks = re.findall(r"```bash\n(.*?)```", text, re.S)
    return [ln.strip() for b in blocks for ln in b.splitlines() if ln.startswith("hopper-replay")]


def test_the_docs_have_replay_examples():
    lines = docs_replay_lines()
    assert len(lines) >= 5 and all("$BAG" in ln for ln in lines), lines


@pytest.mark.parametrize("line", docs_replay_lines())
def test_a_docs_replay_example_runs_as_written(line, bag, graph, ros):
    """Each example, run by bash with $BAG a small bag: exit 0 (a looping one stopped by
    SIGINT, 130, after its second pass; a paused one resumed through its service)."""
    from std_srvs.srv import Trigger

    path, counts = bag
    got = ros.collect(GoalDistance, GOAL, RELIABLE, raw=True)
    env = ros_env(graph.domain_id, {**os.environ, "BAG": str(path)})
    env["PATH"] = f"{Path(sys.executable).parent}{os.pathsep}{env['PATH']}"
    proc = subprocess.Popen(
        ["bash", "-c", f"exec {line}"],
        env=env,
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
        start_new_session=True,
    )
    try:
        words = line.split("#")[0].split()
        if "-p" in words or "--start-paused" in words:
            client = ros.node.create_client(Trigger, RESUME_SERVICE)
            assert client.wait_for_service(timeout_sec=30)
            future = client.call_async(Trigger.Request())
            wait_for(future.done, 20, "the resume's answer")
        if "-l" in words or "--loop" in words:
            wait_for(lambda: len(got) > counts[GOAL], 60, "a second pass")
            os.kill(proc.pid, signal.SIGINT)
            out, _ = finish(proc, 10)
            assert proc.returncode == 130, out
            return
        out, _ = finish(proc, 60)
    finally:
        if proc.poll() is None:
            finish(proc, 10)
    assert proc.returncode == 0, out
    assert "published" in out, out


# ------------------------------------------------------------ memory over a long bag

# The smoke length runs in the suite; ``HOPPER_SOAK_REPLAY_S`` (``make soak``'s length
# is the default of the soak-marked run: a 1,700 s trial at the sim's rates) makes it long.
SMOKE_S = 120.0
SOAK_S = float(os.environ.get("HOPPER_SOAK_REPLAY_S", 1700.0))
# What the replay may gain from 10 % of its messages to its end: its read-ahead queue
# (1,000 messages of at most ~1 kB here) and the chunk being decoded (1 MiB compressed),
# with room for the allocator's arenas. Measured: 92.0 MiB at 10 % and 92.0 MiB peak
# after over the 1,700 s bag (620,502 messages), 90.6 and 92.1 over the smoke's 120 s;
# loaded whole, as the replay did before, that bag took 147 MiB (83.9 -> 231.3 MiB).
GROWTH_LIMIT_B = 16 * 2**20


def rss_bytes(pid: int) -> int:
    status = Path(f"/proc/{pid}/status").read_text()
    return int(re.search(r"VmRSS:\s+(\d+) kB", status).group(1)) * 1024


@pytest.mark.parametrize(
    "bag_s", [SMOKE_S, pytest.param(SOAK_S, marks=pytest.mark.soak)], ids=["smoke", "soak"]
)
@pytest.mark.timeout(900)
def test_a_long_replay_streams_in_bounded_memory(bag_s, graph, ros, tmp_path):
    """A trial's bag of ``bag_s`` s at the sim's rates, replayed as fast as it goes: the
    replay's resident memory at its end is within GROWTH_LIMIT_B of its peak over the
    first 10 % of its messages (progress: the readings a subscriber has seen)."""
    path = tmp_path / "long"
    counts = write_trial_bag(path, bag_s)
    got = ros.collect(GoalDistance, GOAL, RELIABLE, raw=True)
    args = [str(path), "-r", "1000000", "--wait-for", GOAL]
    proc = graph.start_module("replay", REPLAY, args)
    early, late = 0, 0
    while proc.returncode() is None:
        try:
            rss = rss_bytes(proc.pid)
        except (OSError, AttributeError):  # exiting (its memory gone) or gone: no sample
            break
        if len(got) <= counts[GOAL] // 10:
            early = max(early, rss)
        else:
            late = max(late, rss)
        time.sleep(0.05)
    # a process whose memory is let go may not have exited yet: wait for its exit code
    wait_for(lambda: proc.returncode() is not None, 60, "the replay to exit")
    assert proc.returncode() == 0, proc.log_tail()
    assert published(proc.log_tail()) == (sum(counts.values()), len(counts))
    assert early and late, (early, late)
    print(f"\nreplay of {sum(counts.values())} messages ({bag_s:g} s): RSS {early / 2**20:.1f} "
          f"MiB at 10 %, {late / 2**20:.1f} MiB peak after", file=sys.__stdout__)  # fmt: skip
    assert late - early < GROWTH_LIMIT_B
