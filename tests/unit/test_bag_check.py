"""``hopper-bag check`` on run directories written here (no ROS): what it verifies (counts,
log times against sim stamps, metadata.yaml against the MCAP files) and that whatever it
cannot verify is not a pass; of a damaged or untrue metadata.yaml, what ``recover`` and the
tolerant readers (info, analyze, render, replay) do."""

from __future__ import annotations

import random
import struct
from pathlib import Path

import pytest
import yaml

from hopper_sim.common import contract
from hopper_sim.recording.bag import main as bag_main
from hopper_sim.recording.bag_check import CLOCK_TOLERANCE_S, Verdict, check
from hopper_sim.recording.bag_writer import BagWriter, TopicInfo

SIM = {"mode": "lockstep", "duration_s": 1.0, "control_dt_s": 0.05, "tip_rate_hz": 100.0,
       "marker_rate_hz": 0.0, "state_rate_hz": 0.0}  # fmt: skip
JUMP_NS = 1_797_782_035 * 10**9  # the wall clock's epoch time a recorder's log times took


def stamped(t_ns: int) -> bytes:
    """A little-endian CDR message that starts with a stamp (a header's, /clock's)."""
    return b"\x00\x01\x00\x00" + struct.pack("<iI", *divmod(t_ns, 10**9)) + b"\x00" * 8


def published(sim: dict = SIM) -> dict[str, int]:
    """{topic: messages} a trial of ``sim`` publishes (``write_run`` writes them all)."""
    want = contract.expected_counts(
        sim["duration_s"], sim["control_dt_s"], sim["tip_rate_hz"], sim["marker_rate_hz"]
    )
    want[contract.TRIAL_STATUS] = round(sim["duration_s"] / sim["control_dt_s"]) + 1
    return want


def write_run(
    run: Path, sim: dict = SIM, jump_from_s: float | None = None, chunk_every: int = 0
) -> Path:
    """A run directory as run_demo leaves it, holding exactly what a trial of ``sim``
    publishes, logged at each message's stamp; from ``jump_from_s`` on, logged at a wall
    clock instead (a recorder whose use_sim_time was switched off); ``chunk_every``: a
    chunk ended after every so many messages (0: one chunk)."""
    params = run / "params"
    params.mkdir(parents=True)
    doc = {contract.SIM_NODE: {"ros__parameters": sim}}
    (params / f"{contract.SIM_NODE}.yaml").write_text(yaml.safe_dump(doc))
    want = published(sim)
    msgs = []
    for topic, n in want.items():
        period_ns = round(sim["duration_s"] * 1e9 / (n if topic == contract.TIP_STATE else n - 1))
        msgs += [(i * period_ns, topic) for i in range(n)]
    writer = BagWriter(run, compression="none")
    for topic in want:
        writer.add_topic(TopicInfo(topic, contract.TOPIC_TYPES[topic], definition=""))
    for i, (t_ns, topic) in enumerate(sorted(msgs), 1):
        jumped = jump_from_s is not None and t_ns >= jump_from_s * 1e9
        writer.write(topic, stamped(t_ns), t_ns + JUMP_NS if jumped else t_ns)
        if chunk_every and i % chunk_every == 0:
            writer.flush()
    writer.close()
    return run


def run_cli(argv, capsys) -> tuple[int, str, str]:
    return run_cli_main(bag_main, argv, capsys)


def run_cli_main(main, argv, capsys) -> tuple[int, str, str]:
    capsys.readouterr()
    code = main(argv)
    out = capsys.readouterr()
    return code, out.out, out.err


def test_a_whole_run_checks_ok(tmp_path, capsys):
    run = write_run(tmp_path / "run")
    result = check(run)
    assert result.verdict is Verdict.OK and result.rows[contract.TIP_STATE] == (100, 100)
    assert run_cli(["check", str(run)], capsys)[:2] == (0, "run: ok\n1 ok\n")


def test_a_log_clock_that_left_the_sim_stamps_is_not_ok(tmp_path, capsys):
    """The counts all match, but from 0.5 s on the log times are the wall clock's."""
    run = write_run(tmp_path / "run", jump_from_s=0.5)
    result = check(run)
    assert result.verdict is Verdict.CLOCK and result.verdict.failed, result
    assert "stamped 0.500 s was logged at 1797782035.500 s" in result.reason
    assert f"more than {CLOCK_TOLERANCE_S} s apart" in result.reason
    code, out, _ = run_cli(["check", str(run)], capsys)
    assert code == 1 and out.startswith("run: clock: a ") and out.endswith("1 clock\n")
    code, _, _ = run_cli(["check", str(run), "--skip-unverifiable"], capsys)
    assert code == 1  # a verified failure is never skipped


def truncate(mcap: Path) -> None:
    mcap.write_bytes(mcap.read_bytes()[: mcap.stat().st_size // 2])


def flip(mcap: Path) -> None:
    data = bytearray(mcap.read_bytes())
    data[len(data) // 3] ^= 0x10  # inside the chunk of messages: its CRC no longer holds
    mcap.write_bytes(bytes(data))


@pytest.mark.parametrize(
    "damage, word",
    [(truncate, "incomplete: "), (flip, "incomplete: "), (None, "not lockstep: ")],
)
def test_what_check_cannot_verify_fails_unless_skipped(tmp_path, capsys, damage, word):
    sim = SIM if damage else {**SIM, "mode": "realtime"}
    run = write_run(tmp_path / "run", sim)
    if damage:
        damage(run / "run_0.mcap")
    result = check(run)
    assert not result.verdict.verified and str(result).startswith(word), result
    code, out, _ = run_cli(["check", str(run)], capsys)
    assert code == 1 and out.startswith(f"run: {word}"), out
    code, out, _ = run_cli(["check", str(run), "--skip-unverifiable"], capsys)
    assert code == 0 and out.startswith(f"run: skipped: {word}") and out.endswith("1 skipped\n")


def test_a_campaign_with_a_damaged_run_fails_and_says_which(tmp_path, capsys):
    campaign = tmp_path / "campaign"
    write_run(campaign / "a")
    truncate(write_run(campaign / "b") / "b_0.mcap")
    (campaign / "c" / "params").mkdir(parents=True)  # no simulator parameters: not a run
    code, out, _ = run_cli(["check", str(campaign)], capsys)
    lines = out.splitlines()
    assert code == 1 and lines[0] == "a: ok", out
    assert lines[1].startswith("b: incomplete: ") and "PARTIAL" in lines[1], out
    assert lines[2].startswith("c: not a run: ") and lines[3] == "1 incomplete, 1 not a run, 1 ok"
    assert run_cli(["check", str(campaign), "--skip-unverifiable"], capsys)[0] == 0


def test_a_directory_holding_no_run_is_bad_input(tmp_path, capsys):
    empty = tmp_path / "empty"
    empty.mkdir()
    code, out, err = run_cli(["check", str(empty)], capsys)
    assert code == 2 and out == "" and err.count("\n") == 1 and "no run here" in err, err


# ------------------------------------------- metadata.yaml: what rosbag2 opens a bag from
def random_bytes(meta: Path) -> None:
    meta.write_bytes(random.Random(7).randbytes(3000))


def count_off_by_one(meta: Path) -> None:
    """Valid YAML of rosbag2's shape, the bag's total message count one too many."""
    doc = yaml.safe_load(meta.read_text())
    doc["rosbag2_bagfile_information"]["message_count"] += 1
    meta.write_text(yaml.safe_dump(doc, sort_keys=False))


def topic_count_off_by_one(meta: Path) -> None:
    """The total right, the first topic's count one too few."""
    doc = yaml.safe_load(meta.read_text())
    doc["rosbag2_bagfile_information"]["topics_with_message_count"][0]["message_count"] -= 1
    meta.write_text(yaml.safe_dump(doc, sort_keys=False))


def not_yaml(meta: Path) -> None:
    meta.write_text("rosbag2_bagfile_information: [1, 2\n")


def a_list(meta: Path) -> None:
    meta.write_text("- rosbag2_bagfile_information\n")


def another_mapping(meta: Path) -> None:
    doc = yaml.safe_load(meta.read_text())
    meta.write_text(yaml.safe_dump({"rosbag2_bag_information": doc}))


def without_files(meta: Path) -> None:
    doc = yaml.safe_load(meta.read_text())
    doc["rosbag2_bagfile_information"]["relative_file_paths"] = []
    meta.write_text(yaml.safe_dump(doc, sort_keys=False))


TOTAL = sum(published().values())  # the messages of write_run's bag
FIRST = next(iter(published()))  # its first topic, first in its metadata.yaml
# damage -> what the one line says of it (its start)
METADATA_DAMAGE = {
    random_bytes: "not UTF-8 text",
    not_yaml: "not YAML (line 2: ",
    a_list: "not a mapping but list",
    another_mapping: "no rosbag2_bagfile_information mapping",
    count_off_by_one: f"message_count is {TOTAL + 1}, the MCAP files hold {TOTAL}",
    topic_count_off_by_one: f"topics_with_message_count gives {FIRST} "
    f"{published()[FIRST] - 1} messages, the MCAP files hold {published()[FIRST]}",
    without_files: "relative_file_paths lists [], the bag holds ['run_0.mcap']",
}


@pytest.fixture(params=list(METADATA_DAMAGE), ids=lambda f: f.__name__)
def bad_metadata(request, tmp_path) -> tuple[Path, str]:
    """A whole run (its MCAP files intact) whose metadata.yaml is damaged, and what the
    check's line says of it."""
    run = write_run(tmp_path / "run")
    request.param(run / "metadata.yaml")
    return run, METADATA_DAMAGE[request.param]


def test_a_run_whose_metadata_yaml_is_damaged_fails_the_check(bad_metadata, capsys):
    """The MCAP files hold every message the trial published; rosbag2 cannot open the bag
    (or would show wrong counts): not ok, never skipped, and the line says what to do."""
    run, says = bad_metadata
    result = check(run)
    assert result.verdict is Verdict.BAD_METADATA and result.verdict.failed, result
    assert result.reason.startswith(f"{run / 'metadata.yaml'}: {says}"), result.reason
    code, out, err = run_cli(["check", str(run)], capsys)
    lines = out.splitlines()
    assert code == 1 and not err and len(lines) == 2, (code, out, err)
    assert lines[0].startswith(f"run: bad metadata: {run / 'metadata.yaml'}: {says}"), out
    assert lines[0].endswith(f"; hopper-bag recover {run} writes one from the MCAP files")
    assert lines[1] == "1 bad metadata"
    assert run_cli(["check", str(run), "--skip-unverifiable"], capsys)[0] == 1


def test_recover_writes_a_metadata_yaml_the_check_passes(bad_metadata, capsys):
    """Beside the bag, as for a killed recorder's: every message, metadata.yaml from the
    MCAP files, the run's params/ along so the check can verify the result."""
    run, says = bad_metadata
    code, out, err = run_cli(["recover", str(run)], capsys)
    fixed = run.with_name("run_recovered")
    assert code == 0 and not err, err
    assert out.startswith(f"recovered {TOTAL} messages into {fixed} (source: {TOTAL} "), out
    assert f"; {run / 'metadata.yaml'}: {says}" in out, out
    assert run_cli(["check", str(fixed)], capsys) == (0, "run_recovered: ok\n1 ok\n", "")
    meta = yaml.safe_load((fixed / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert meta["message_count"] == TOTAL
    assert meta["relative_file_paths"] == ["run_recovered_0.mcap"]


def test_bag_info_reads_the_mcap_files_and_says_the_metadata_yaml_is_damaged(bad_metadata, capsys):
    run, says = bad_metadata
    code, out, err = run_cli(["info", str(run)], capsys)
    assert code == 1, (code, err)  # readable but damaged: recover it
    assert err.startswith(f"hopper-bag: warning: {run / 'metadata.yaml'}: {says}"), err
    assert err.endswith("; read the MCAP files directly\n") and err.count("\n") == 1, err
    assert f"Messages:          {TOTAL}" in out
    assert out.endswith(f"{TOTAL} messages from 1 file(s), complete\n"), out


def test_the_writers_own_metadata_yaml_agrees_with_its_mcap_files_when_split(tmp_path):
    """No false alarm: a bag of several files, a topic without messages (listed, 0); and
    each file's count is held against its file's."""
    from hopper_sim.recording.bag_reader import ReadReport, read_bag

    writer = BagWriter(tmp_path / "split", compression="none", max_file_bytes=4096)
    for topic in (contract.CLOCK, contract.TIP_STATE, contract.MARKERS):  # no marker written
        writer.add_topic(TopicInfo(topic, contract.TOPIC_TYPES[topic], definition=""))
    for k in range(400):
        writer.write(contract.TIP_STATE if k % 3 else contract.CLOCK, stamped(k), k)
    writer.close()
    report = ReadReport()
    assert sum(1 for _ in read_bag(tmp_path / "split", report)) == 400
    assert len(report.files) > 2 and report.complete and report.metadata == "", report
    meta = tmp_path / "split" / "metadata.yaml"
    doc = yaml.safe_load(meta.read_text())
    files = doc["rosbag2_bagfile_information"]["files"]
    n = files[1]["message_count"]
    files[1]["message_count"], files[2]["message_count"] = n - 1, files[2]["message_count"] + 1
    meta.write_text(yaml.safe_dump(doc))  # the totals right, one message in the wrong file
    report = ReadReport()
    assert sum(1 for _ in read_bag(tmp_path / "split", report)) == 400
    assert report.metadata == (
        f"{meta}: files gives split_1.mcap {n - 1} messages, the MCAP files hold {n}"
    )


READING_S = 0.05  # the viewable bag's period (s)


def write_viewable_run(run: Path, n: int = 5) -> Path:
    """A small trial's bag of real messages, to analyse, render and replay: the robot's
    URDF, ``n`` poses of its foot (/tf, /joint_states) and goal readings."""
    from geometry_msgs.msg import TransformStamped
    from rclpy.serialization import serialize_message
    from sensor_msgs.msg import JointState
    from std_msgs.msg import String
    from tf2_msgs.msg import TFMessage

    from hopper_interfaces_msgs.msg import GoalDistance
    from hopper_sim.body.robot_description import urdf
    from hopper_sim.body.robot_params import load_robot_params
    from hopper_sim.common.ros_time import to_stamp

    topics = (contract.ROBOT_DESCRIPTION, contract.TF, contract.JOINT_STATES,
              contract.GOAL_DISTANCE)  # fmt: skip
    writer = BagWriter(run)
    for topic in topics:
        writer.add_topic(TopicInfo(topic, contract.TOPIC_TYPES[topic]))
    description = String(data=urdf(load_robot_params()))
    writer.write(contract.ROBOT_DESCRIPTION, serialize_message(description), 0)
    for k in range(n):
        t_ns = round(k * READING_S * 1e9)
        foot = TransformStamped(child_frame_id="foot")
        foot.header.stamp, foot.header.frame_id = to_stamp(t_ns), "world"
        foot.transform.translation.x, foot.transform.rotation.w = k * 1e-2, 1.0
        writer.write(contract.TF, serialize_message(TFMessage(transforms=[foot])), t_ns)
        writer.write(contract.JOINT_STATES, serialize_message(JointState(header=foot.header)), t_ns)
        reading = GoalDistance(header=foot.header, distance_m=1.4 - k * 1e-2)
        writer.write(contract.GOAL_DISTANCE, serialize_message(reading), t_ns)
    writer.close()
    return run


class FakePlayer:
    """Stands in for the replay's ROS side (no graph in a unit test): every message it is
    given counts as published."""

    def __init__(self, _node, topics, _opts):
        self.pubs, self.sent = dict(topics), 0

    def wait_for_subscribers(self) -> bool:
        return True

    def play(self, first, stream, _reopen=None) -> int:
        while first is not None:  # the stream to its end, as a pass of the player
            self.pubs.setdefault(first.topic.name, None)
            self.sent, first = self.sent + 1, stream.next(5.0)
        return self.sent


@pytest.fixture
def no_ros(monkeypatch):
    from hopper_sim.recording import replay_session

    class Node:
        def destroy_node(self):
            pass

    monkeypatch.setattr(replay_session, "init", lambda _argv: None)
    monkeypatch.setattr(replay_session.rclpy, "create_node", lambda _name: Node())
    monkeypatch.setattr(replay_session.rclpy, "try_shutdown", lambda: None)
    monkeypatch.setattr(replay_session, "Player", FakePlayer)


def tolerant_readers(run: Path, work: Path) -> dict:
    """{command: (main, argv)} of the readers that go on from the MCAP files."""
    from hopper_sim.analysis.cli import main as analyze_main
    from hopper_sim.recording.replay import main as replay_main
    from hopper_sim.viewing.cli import main as render_main

    video = ["--out", str(work / "v.gif"), "--speed", "0.1", "--fps", "2", "--width", "160",
             "--height", "120"]  # fmt: skip
    return {
        "hopper-analyze": (analyze_main, [str(run), "--out", str(work / "out"), "--no-figures"]),
        "hopper-render": (render_main, [str(run), *video]),
        "hopper-replay": (replay_main, [str(run)]),
    }


@pytest.mark.parametrize(
    "damage", [None, random_bytes, count_off_by_one], ids=lambda f: f.__name__ if f else "sound"
)
@pytest.mark.parametrize("reader", ["hopper-analyze", "hopper-render", "hopper-replay"])
def test_the_tolerant_readers_warn_of_a_damaged_metadata_yaml_in_one_line(
    reader, damage, tmp_path, capsys, no_ros
):
    """They go on from the MCAP files (exit 0; the replay plays every message), with one
    line on stderr naming the metadata.yaml and saying so; none for a sound bag."""
    run = write_viewable_run(tmp_path / "run")
    if damage:
        damage(run / "metadata.yaml")
    main, argv = tolerant_readers(run, tmp_path)[reader]
    code, out, err = run_cli_main(main, argv, capsys)
    assert code == 0, (code, err)
    played = "published 16 messages on 4 topics"  # 1 URDF, 5 each of /tf, /joint_states, d
    assert (played if reader == "hopper-replay" else "wrote ") in out
    warnings = [line for line in err.splitlines() if "warning" in line]  # not the progress bar
    if damage is None:
        assert warnings == [], err
        return
    assert len(warnings) == 1 and "metadata.yaml" in err, err
    assert warnings[0].startswith(f"{reader}: warning: {run / 'metadata.yaml'}: "), err
    assert warnings[0].endswith("; read the MCAP files directly"), err


@pytest.mark.parametrize("chunked", [False, True])
def test_messages_read_alike_in_a_chunk_or_outside_one(chunked, tmp_path):
    """An MCAP file written without chunks (another writer's) reads as a chunked one: the
    same topics, log times and bytes, complete."""
    from mcap.writer import Writer

    from hopper_sim.recording.bag_reader import ReadReport, read_bag

    path = tmp_path / "bag_0.mcap"
    with open(path, "wb") as fh:
        w = Writer(fh, use_chunking=chunked)
        w.start(profile="ros2")
        sid = w.register_schema("std_msgs/msg/String", "ros2msg", b"string data")
        cid = w.register_channel("/t", "cdr", sid)
        for i in range(3):
            w.add_message(cid, log_time=i, data=bytes([i]), publish_time=i)
        w.finish()
    report = ReadReport()
    got = [(m.topic.name, m.log_time_ns, m.data) for m in read_bag(path, report)]
    assert got == [("/t", i, bytes([i])) for i in range(3)]
    assert report.complete and report.messages == 3 and report.topic_counts["/t"] == 3


def _read_alike(path: Path) -> tuple:
    """What ``read_bag`` gives of ``path``, in the terms of a ``Tally``: its report,
    counts per (topic, type), first and last log time, the furthest stamp."""
    from collections import Counter

    from hopper_sim.recording.bag_info import STAMPED
    from hopper_sim.recording.bag_reader import ReadReport, read_bag

    report, counts, times, furthest = ReadReport(), Counter(), [], None
    for m in read_bag(path, report):
        counts[(m.topic.name, m.topic.type)] += 1
        times.append(m.log_time_ns)
        if m.topic.name in STAMPED:
            sec, nsec = struct.unpack_from("<iI", m.data, 4)
            off = (abs(m.log_time_ns - (sec * 10**9 + nsec)), m.topic.name)
            if furthest is None or off > furthest[:2]:
                furthest = (*off, sec * 10**9 + nsec, m.log_time_ns)
    ends = (times[0], times[-1]) if times else (None, None)
    return report, counts, ends, furthest


@pytest.mark.parametrize("damage", [None, truncate, flip])
def test_a_tally_counts_what_read_bag_gives(tmp_path, damage):
    """The check's pass (``tally_bag``: messages counted where they lie) finds what
    reading every message finds: the same report (damage, counts, where it stopped),
    counts per topic, first and last log time and the stamp furthest from its log time."""
    from hopper_sim.recording.bag_info import STAMPED
    from hopper_sim.recording.bag_reader import ReadReport, tally_bag

    run = write_run(tmp_path / "run", jump_from_s=0.5, chunk_every=40)
    if damage:
        damage(run / "run_0.mcap")
    want_report, counts, ends, furthest = _read_alike(run)
    report = ReadReport()
    tally = tally_bag(run, STAMPED, report)
    assert report == want_report and (damage is None) == report.complete, report.describe()
    assert tally.counts == counts and sum(counts.values()) == report.messages > 0
    assert (tally.start_ns, tally.end_ns) == ends and tally.furthest == furthest
    assert furthest[0] > JUMP_NS / 2 if damage is None else True  # the jump was counted
