"""``hopper-replay``'s command line and its stream, ``hopper-urdf``, without a graph."""

from __future__ import annotations

import math
import time
from pathlib import Path

import pytest
from bag_helpers import write_trial_bag

from hopper_sim.common import contract
from hopper_sim.recording.bag_reader import ReadReport, read_bag
from hopper_sim.recording.playback import PlayOptions, ReadAhead
from hopper_sim.recording.replay import parse_args

GOAL, CLOCK = contract.GOAL_DISTANCE, contract.CLOCK


@pytest.fixture(scope="module")
def bag(tmp_path_factory) -> Path:
    path = tmp_path_factory.mktemp("stream") / "trial"
    write_trial_bag(path, 2.0)
    return path


@pytest.mark.parametrize(
    "argv",
    [
        ["B", "--topics", GOAL, CLOCK],
        ["--topics", GOAL, CLOCK, "B"],
        ["--topics", GOAL, "--topics", CLOCK, "B"],
        ["--topics", GOAL, CLOCK, "B", "--rate", "2"],
    ],
)
def test_the_bag_may_come_before_or_after_the_topics(argv):
    bag, opts = parse_args(argv)
    assert bag == Path("B") and opts.topics == (GOAL, CLOCK)


def test_an_existing_bag_is_found_among_several_lists(tmp_path):
    bag, opts = parse_args(["--topics", GOAL, str(tmp_path), "--wait-for", GOAL])
    assert bag == tmp_path and opts.topics == (GOAL,) and opts.wait_for == (GOAL,)
    bag, opts = parse_args(["--exclude-topics", "/tf", "B", "-l", "-r", "3"])
    assert (bag, opts.exclude_topics, opts.loop, opts.rate) == (Path("B"), ("/tf",), True, 3.0)


def test_the_defaults_are_ros2_bag_plays():
    """No wait for subscribers, no end to a wait, the whole bag, 1,000 read ahead."""
    _bag, opts = parse_args(["B"])
    assert opts.wait_for == () and opts.wait_timeout_s == math.inf
    assert opts.playback_duration_s == math.inf and opts.read_ahead == 1000
    assert not opts.start_paused and opts.delay_s == 0.0


@pytest.mark.parametrize("text", ["0", "inf", "-1"])
def test_a_wait_timeout_of_0_inf_or_below_0_is_for_ever(text):
    assert parse_args(["B", "--wait-timeout", text])[1].wait_timeout_s == math.inf


@pytest.mark.parametrize(
    "argv",
    [[], ["--topics", "B"], ["B", "-r", "0"], ["B", "--wait-timeout", "nan"], ["B", "-d", "-1"]],
)
def test_bad_arguments_are_one_line_and_exit_2(argv, capsys):
    with pytest.raises(SystemExit) as e:
        parse_args(argv)
    err = capsys.readouterr().err
    assert e.value.code == 2 and err.count("\n") == 1 and "Traceback" not in err, err


def test_plays_follows_topics_exclude_and_clock():
    opts = PlayOptions(topics=(GOAL, CLOCK), exclude_topics=(CLOCK,))
    assert opts.plays(GOAL) and not opts.plays(CLOCK) and not opts.plays("/tf")
    assert not PlayOptions(clock_hz=100.0).plays(CLOCK)  # the replay's own /clock instead


def test_the_stream_gives_every_played_message_in_log_time_order(bag):
    opts = PlayOptions(exclude_topics=("/tf",))
    want = [(m.topic.name, m.log_time_ns) for m in read_bag(bag) if m.topic.name != "/tf"]
    got = []
    with ReadAhead(bag, opts) as stream:
        while (m := stream.next(5.0)) is not None:
            got.append((m.topic.name, m.log_time_ns))
        assert stream.next(5.0) is None  # the end stays the end
        assert stream.report.complete
    assert got == want
    assert [t for _n, t in got] == sorted(t for _n, t in got)


def test_the_stream_reads_no_further_ahead_than_its_queue(bag):
    """With a queue of 10, the reader stops 10 messages (and the one it holds) ahead of
    the player, whatever the bag's length: the memory is bounded."""
    report = ReadReport()
    with ReadAhead(bag, PlayOptions(read_ahead=10), report) as stream:
        stream.next(5.0)
        deadline = time.monotonic() + 10
        while stream._queue.qsize() < 10 and time.monotonic() < deadline:
            time.sleep(0.01)
        time.sleep(0.2)  # the reader, if it were not bounded, would have read on
        assert stream._queue.qsize() == 10
        assert report.messages <= 1 + 10 + 1
        total = sum(1 for _ in read_bag(bag))
        assert total > 100


# ------------------------------------------------------------------ hopper-urdf


def test_hopper_urdf_parses_with_the_body_s_links_and_joints(tmp_path, capsys):
    """The URDF written is the body's (urdf_parser_py reads it): the foot, eight beam
    segments, the motor and the rotor; a spring joint between segments, the fixed tip,
    the rotor's continuous joint."""
    from urdf_parser_py.urdf import URDF

    from hopper_sim.body.robot_description import spring_joints
    from hopper_sim.body.robot_params import load_robot_params
    from hopper_sim.viewing.urdf_cli import main

    out = tmp_path / "hopper.urdf"
    assert main(["--out", str(out)]) == 0
    robot = URDF.from_xml_string(out.read_bytes())
    p = load_robot_params()
    springs = [j.name for j in spring_joints(p)]
    assert [link.name for link in robot.links] == [
        "foot",
        *(f"seg{i + 1}" for i in range(len(springs))),
        "motor",
        "rotor",
    ]
    assert [j.name for j in robot.joints] == [*springs, "tip", "rotor_joint"]
    assert [j.type for j in robot.joints] == ["revolute"] * len(springs) + ["fixed", "continuous"]
    assert robot.get_root() == "foot"
    capsys.readouterr()
    assert main([]) == 0
    assert capsys.readouterr().out == out.read_text()  # stdout without --out


@pytest.mark.parametrize("bad", ["model", "out"])
def test_hopper_urdf_bad_input_is_one_line_and_exit_2(bad, tmp_path, capsys):
    from hopper_sim.viewing.urdf_cli import main

    argv = ["--model-file", str(tmp_path / "missing.yaml")] if bad == "model" else []
    argv += ["--out", str(tmp_path / "no" / "such" / "dir.urdf")] if bad == "out" else []
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.startswith("hopper-urdf: ") and err.count("\n") == 1, err
    assert not (tmp_path / "no").exists()
