"""Recorder, replay and offline analysis on real graphs and real MCAP files, read back by
independent readers (rosbags, mcap_ros2)."""

from __future__ import annotations

import os
import re
import shutil
import signal
import time
from collections import defaultdict
from pathlib import Path

import numpy as np
import pytest
import yaml
from conftest import wait_for
from mcap.reader import make_reader
from process_helpers import run_to_end
from rclpy.serialization import deserialize_message
from ros_helpers import participant_waits
from rosgraph_msgs.msg import Clock

from hopper_interfaces_msgs.msg import GoalDistance, RotorCommand, TipState, TrialStatus
from hopper_sim.analysis.trials import load_trial, summary_row
from hopper_sim.common import contract
from hopper_sim.common.contract import Outcome, Status
from hopper_sim.common.ros_time import stamp_ns
from hopper_sim.launch.trial_runner import TrialGraph, TrialSpec, node_params, write_params
from hopper_sim.recording.bag_check import Verdict, check
from hopper_sim.recording.bag_reader import ReadReport, read_bag
from hopper_sim.recording.bag_recover import recover
from hopper_sim.ros import qos

# tip samples per control period, from the sim node's own YAML (tip_rate_hz * 0.05 s)
TIPS_PER_PERIOD = round(node_params("sim")["tip_rate_hz"] * node_params("sim")["control_dt_s"])

DURATION_S = 3.0


def run_trial(run_dir: Path, duration_s: float = DURATION_S, **asm) -> None:
    spec = TrialSpec(
        run_dir=run_dir,
        overrides={"sim": {"duration_s": duration_s}, "asm": {"sigma": 200.0, "seed": 5, **asm}},
        labels={"trial": "0"},
    )
    codes, _ = run_to_end(spec)
    assert codes == {"recorder": 0, "asm": 0, "sim": 0}, codes


@pytest.fixture(scope="module")
def recorded(tmp_path_factory) -> Path:
    run_dir = tmp_path_factory.mktemp("rec") / "trial"
    run_trial(run_dir)
    return run_dir


def payloads_by_topic(bag) -> dict[str, list[bytes]]:
    out = defaultdict(list)
    for m in read_bag(bag):
        out[m.topic.name].append(m.data)
    return out


def test_bag_layout_and_metadata(recorded):
    mcap_path = recorded / f"{recorded.name}_0.mcap"
    meta = yaml.safe_load((recorded / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert meta["version"] == 9 and meta["storage_identifier"] == "mcap"
    assert meta["relative_file_paths"] == [mcap_path.name]
    with open(mcap_path, "rb") as f:
        reader = make_reader(f)
        header, summary = reader.get_header(), reader.get_summary()
        assert header.profile == "ros2"
        for schema in summary.schemas.values():
            assert schema.encoding == "ros2msg" and schema.name.count("/") == 2
        for ch in summary.channels.values():
            assert ch.message_encoding == "cdr"
            assert ch.metadata["topic_type_hash"].startswith("RIHS01_")
            assert yaml.safe_load(ch.metadata["offered_qos_profiles"])[0]["reliability"]
        tip = next(s for s in summary.schemas.values() if s.name.endswith("TipState"))
        assert ("=" * 80 + "\nMSG: std_msgs/Header\n") in tip.data.decode()
        records = {m.name: m.metadata for m in reader.iter_metadata()}
        assert "serialized_metadata" in records["rosbag2"]
        times = [msg.log_time for _s, _c, msg in reader.iter_messages(log_time_order=False)]
    # The log times are the recorder's sim time: 0 before its first /clock, then the
    # last /clock it took, which lags the graph (the last message of a 3 s trial logged
    # at 2.95 s in 3 of 9 trials measured: not the trial's duration).
    clocks = {
        stamp_ns(deserialize_message(m.data, Clock).clock)
        for m in read_bag(recorded)
        if m.topic.name == contract.CLOCK
    }
    assert times == sorted(times) and set(times) <= clocks | {0}
    assert max(clocks) == round(DURATION_S * 1e9)
    counts = {
        t["topic_metadata"]["name"]: t["message_count"] for t in meta["topics_with_message_count"]
    }
    actual = {k: len(v) for k, v in payloads_by_topic(recorded).items()}
    assert counts == actual and meta["message_count"] == sum(actual.values())
    steps = round(DURATION_S / 0.05)
    assert actual[contract.GOAL_DISTANCE] == steps + 1
    assert actual[contract.TIP_STATE] == steps * TIPS_PER_PERIOD
    result = check(recorded)  # the same contract, as `python -m hopper_sim.recording.bag check`
    assert result.verdict is Verdict.OK
    assert result.rows[contract.TIP_STATE] == (steps * TIPS_PER_PERIOD,) * 2
    assert meta["custom_data"]["sigma"] == "200.0" and meta["custom_data"]["trial"] == "0"


@pytest.mark.parametrize("which", ["dir", "mcap"])
def test_rosbags_reads_every_message_with_the_bag_schemas_alone(recorded, which):
    from rosbags.rosbag2 import Reader
    from rosbags.typesys import Stores, get_types_from_msg, get_typestore

    path = recorded if which == "dir" else recorded / f"{recorded.name}_0.mcap"
    store = get_typestore(Stores.EMPTY)  # knows no types: only the bag's schemas
    with Reader(path) as r:
        types = {}
        for c in r.connections:
            types.update(get_types_from_msg(c.msgdef.data, c.msgtype))
        store.register(types)
        n = 0
        for c, _t, raw in r.messages():
            msg = store.deserialize_cdr(raw, c.msgtype)
            n += 1
            if c.topic == contract.GOAL_DISTANCE:
                assert 0.5 < msg.distance_m < 2.0
        assert n == r.message_count > 0


def test_mcap_ros2_decodes_every_message(recorded):
    from mcap_ros2.reader import read_ros2_messages

    n = sum(1 for _ in read_ros2_messages(str(recorded / f"{recorded.name}_0.mcap")))
    assert n == sum(len(v) for v in payloads_by_topic(recorded).values())


def test_offline_analysis_matches_live_metrics(recorded):
    from mcap_ros2.reader import read_ros2_messages

    live = [
        m.ros_msg
        for m in read_ros2_messages(
            str(recorded / f"{recorded.name}_0.mcap"), topics=[contract.TRIAL_METRICS]
        )
    ][-1]
    trial = load_trial(recorded)
    row = summary_row(trial)
    assert trial.report.complete
    assert live.readings == trial.metrics.readings == round(DURATION_S / 0.05) + 1
    assert live.mean_distance_m == row["mean_distance_m"]
    assert live.min_distance_m == row["min_distance_m"]
    assert live.switches == row["switches"] and live.unstable == bool(row["unstable"])
    assert row["sigma"] == 200.0 and row["seed"] == 5 and row["duration_s"] == DURATION_S


def test_replay_into_a_second_recorder_is_identical(recorded, graph, tmp_path):
    params = write_params(
        "recorder", tmp_path, {"bag_path": str(tmp_path / "copy"), "publish_metrics": False}
    )
    graph.start_module(
        "recorder2", "hopper_sim.nodes.recorder_node", ["--ros-args", "--params-file", str(params)]
    )
    replay = graph.start_module(
        "replay", "hopper_sim.recording.replay", [str(recorded), "--rate", "4", "--wait-for", "*"]
    )
    wait_for(lambda: replay.returncode() is not None, 120, "the replay to end")
    assert replay.returncode() == 0, replay.log_tail()
    assert graph.stop_node(graph.nodes[0]) == 0
    original, copy = payloads_by_topic(recorded), payloads_by_topic(tmp_path / "copy")
    assert set(copy) == set(original)
    for topic in original:
        assert copy[topic] == original[topic], topic  # same count, order and bytes


def test_replay_into_a_live_controller_reproduces_its_commands(recorded, graph, ros, tmp_path):
    params = write_params("asm", tmp_path, {"sigma": 200.0, "seed": 5})
    cmds = ros.collect(RotorCommand, contract.ROTOR_COMMAND, qos.CONTROL)
    graph.start_module(
        "asm",
        "hopper_asm.asm_node",
        ["--ros-args", "--params-file", str(params), "-p", "use_sim_time:=true"],
    )
    replay = graph.start_module(
        "replay",
        "hopper_sim.recording.replay",
        [
            str(recorded),
            "--topics",
            contract.GOAL_DISTANCE,
            "--clock",
            "--rate",
            "4",
            "--wait-for",
            contract.GOAL_DISTANCE,
        ],
    )
    wait_for(lambda: replay.returncode() is not None, 120, "the replay to end")
    assert replay.returncode() == 0, replay.log_tail()

    def key(c):  # padding bytes between CDR fields are undefined: compare the values
        return (stamp_ns(c.header.stamp), c.omega_rad_s)

    recorded_cmds = [
        key(deserialize_message(m.data, RotorCommand))
        for m in read_bag(recorded)
        if m.topic.name == contract.ROTOR_COMMAND
    ]
    wait_for(lambda: len(cmds) >= len(recorded_cmds), 30, "the controller's commands")
    assert len(recorded_cmds) >= round(DURATION_S / 0.05)
    assert [key(c) for c in cmds] == recorded_cmds


def test_sigkill_leaves_every_message_older_than_the_flush_interval(tmp_path):
    """A participant receives what the recorder receives. The recorder is killed with
    SIGKILL more than one flush period (1 s) plus a margin after the participant had its
    first N messages: all N are read back from the bag, and the bag recovers whole."""
    from ros_helpers import TestParticipant

    run_dir = tmp_path / "killed"
    waits = participant_waits(contract.TIP_STATE, contract.GOAL_DISTANCE)
    trial = TrialGraph(
        TrialSpec(
            run_dir=run_dir,
            overrides={"sim": {"duration_s": 120.0, **waits}},
        )
    )
    part = TestParticipant(trial.domain_id)
    try:
        got = {
            contract.TIP_STATE: part.collect(TipState, contract.TIP_STATE, qos.STREAM, raw=True),
            contract.GOAL_DISTANCE: part.collect(
                GoalDistance, contract.GOAL_DISTANCE, qos.CONTROL, raw=True
            ),
        }
        trial.start()
        recorder = next(n for n in trial.graph.nodes if n.name == "recorder")
        wait_for(lambda: len(got[contract.TIP_STATE]) > 2000, 120, "2000 tip states")
        seen = {t: list(v) for t, v in got.items()}  # the cut: what had arrived by now
        cut = time.monotonic()
        wait_for(lambda: time.monotonic() - cut > 1.3, 5, "a flush period and a margin")
        os.kill(recorder.pid, signal.SIGKILL)
        wait_for(lambda: recorder.returncode() is not None, 10, "the recorder to die")
    finally:
        trial.stop()
        part.close()
    report = ReadReport()
    in_bag = defaultdict(set)
    for m in read_bag(run_dir, report):
        in_bag[m.topic.name].add(bytes(m.data))
    assert not report.complete  # no footer: it was killed
    for t, msgs in seen.items():
        lost = [i for i, data in enumerate(msgs) if bytes(data) not in in_bag[t]]
        assert not lost, f"{t}: {len(lost)} of {len(msgs)} lost, first {lost[:5]}"
    rep = recover(run_dir, tmp_path / "recovered")
    assert rep.messages == sum(len(v) for v in payloads_by_topic(tmp_path / "recovered").values())
    meta = yaml.safe_load((tmp_path / "recovered" / "metadata.yaml").read_text())
    assert meta["rosbag2_bagfile_information"]["message_count"] == rep.messages
    recovered = load_trial(tmp_path / "recovered")
    assert recovered.report.complete and recovered.metrics.readings >= len(
        seen[contract.GOAL_DISTANCE]
    )


def test_recorder_options_exclude_no_compression_and_split(tmp_path):
    run_dir = tmp_path / "split"
    spec = TrialSpec(
        run_dir=run_dir,
        overrides={
            "sim": {"duration_s": 3.0},
            "recorder": {
                "exclude_regex": "^/hopper/(tip_state|markers)$",
                "compression": "none",
                "max_bag_duration_s": 1.0,
            },
        },
    )
    run_to_end(spec)
    files = sorted(run_dir.glob("*.mcap"))
    assert len(files) >= 3  # 3 s of sim time split every 1 s
    meta = yaml.safe_load((run_dir / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert meta["relative_file_paths"] == [f"split_{i}.mcap" for i in range(len(files))]
    recorded = payloads_by_topic(run_dir)
    assert contract.TIP_STATE not in recorded and contract.MARKERS not in recorded
    assert len(recorded[contract.GOAL_DISTANCE]) == 61
    with open(files[0], "rb") as f:
        chunk = next(c for c in make_reader(f).get_summary().chunk_indexes)
        assert chunk.compression == ""
    from rosbags.rosbag2 import Reader

    with Reader(run_dir) as r:
        assert r.message_count == sum(len(v) for v in recorded.values())


def logged_goal_readings(bag) -> list[tuple[int, int]]:
    """(log time, header stamp) of each GoalDistance of the bag, in log-time order. The
    two differ: a recorder of a multi-process graph logs a message at its own clock when
    it takes it: from 0.3 s before the stamp to 0.65 s after it in nine 3 s trials
    measured here."""
    return [
        (m.log_time_ns, stamp_ns(deserialize_message(m.data, GoalDistance).header.stamp))
        for m in read_bag(bag)
        if m.topic.name == contract.GOAL_DISTANCE
    ]


def test_replay_start_offset_and_loop(recorded, graph, ros):
    """--start-offset skips by the bag's log time, as ``ros2 bag play``: the replay starts
    at the first reading logged 2 s or more after the first played one, whatever its
    stamp; --loop starts over there. Expected from the bag itself: expecting the reading
    stamped 2.0 s failed in 4 of 8 runs (the first came stamped 1.55 to 2.3 s)."""
    logged = logged_goal_readings(recorded)
    t0 = logged[0][0] + round(2e9)
    expected = [stamp for log_ns, stamp in logged if log_ns >= t0]
    assert 0 < len(expected) < len(logged)  # the offset skips some, not all
    # the loop sends ~200 a wall second: a deep history, so a slow test process drops none
    got = ros.collect(GoalDistance, contract.GOAL_DISTANCE, 1000)
    replay = graph.start_module(
        "replay",
        "hopper_sim.recording.replay",
        [
            str(recorded),
            "--topics",
            contract.GOAL_DISTANCE,
            "--start-offset",
            "2.0",
            "--rate",
            "10",
            "--loop",
            "--wait-for",
            contract.GOAL_DISTANCE,
        ],
    )
    per_pass = len(expected)
    wait_for(lambda: len(got) >= 2 * per_pass + 1, 60, "two passes of the replay")
    assert graph.stop_node(replay) == contract.ExitCode.INTERRUPTED  # a loop ends on SIGINT
    stamps = [stamp_ns(m.header.stamp) for m in got[: 2 * per_pass + 1]]
    assert stamps[:per_pass] == expected
    assert stamps[per_pass:] == expected + expected[:1]  # the loop starts over, the same


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGINT], ids=["SIGTERM", "SIGINT"])
@pytest.mark.parametrize("phase", ["between two messages", "while waiting for a subscriber"])
def test_a_signal_stops_a_waiting_replay(recorded, graph, ros, sig, phase):
    """Between two messages 50,000 s apart (--rate 1e-6) or waiting for a subscriber that
    never comes, SIGTERM and SIGINT stop the replay: exit 130 (``ExitCode.INTERRUPTED``),
    the log saying where it stopped. (Before, SIGTERM left it waiting: alive 16 s after
    ``timeout 8``.)"""
    between = phase == "between two messages"
    # The readings logged at the first one's log time go out at once; the next is at
    # least a control period (50 ms) of the recorder's clock later: 50,000 s at 1e-6.
    logged = [m.log_time_ns for m in read_bag(recorded) if m.topic.name == contract.GOAL_DISTANCE]
    at_once = logged.count(logged[0]) if between else 0
    got = ros.collect(GoalDistance, contract.GOAL_DISTANCE, qos.CONTROL)
    # waiting: on a played topic nobody subscribes to (the recorded /clock)
    wait = contract.GOAL_DISTANCE if between else contract.CLOCK
    replay = graph.start_module(
        "replay",
        "hopper_sim.recording.replay",
        [str(recorded), "--topics", contract.GOAL_DISTANCE, *([] if between else [contract.CLOCK])]
        + ["--rate", "1e-6"]
        + ["--wait-for", wait, "--wait-timeout", "600"],
    )
    if between:
        wait_for(lambda: len(got) >= at_once, 60, "the replay's first messages")
    else:
        wait_for(
            lambda: ros.node.count_publishers(contract.GOAL_DISTANCE), 60, "the replay's publisher"
        )
    t0 = time.monotonic()
    os.kill(replay.pid, sig)
    wait_for(lambda: replay.returncode() is not None, 10, "the replay to stop")
    print(f"stopped in {time.monotonic() - t0:.3f} s")
    assert replay.returncode() == contract.ExitCode.INTERRUPTED, replay.log_tail()
    where = f"after {at_once} messages" if between else phase
    assert f"stopped by a signal {where}" in replay.log_tail(), replay.log_tail()
    assert len(got) == at_once


def test_a_strangers_flood_is_not_recorded_and_the_trial_loses_nothing(tmp_path):
    """A std_msgs/String flood on another topic of the domain during a lockstep trial:
    the bag holds the graph's topics only, every message the trial published
    (bag check: ok), and none of the flood."""
    import subprocess
    import sys

    from conftest import REPO

    run_dir = tmp_path / "run"
    trial = TrialGraph(TrialSpec(run_dir=run_dir, overrides={"sim": {"duration_s": 10.0}}))
    flood = None
    try:
        trial.start()
        flood = subprocess.Popen(
            [
                sys.executable,
                str(REPO / "tests" / "helpers" / "flood.py"),
                "/flood",
                "300000",
                "60",
            ],
            env=trial.graph.env,
            stdout=subprocess.PIPE,
            text=True,
        )
        assert trial.wait() == Outcome(Status.FINISHED)
    finally:
        trial.stop()
        if flood is not None:  # it stops itself after 8 s (or 500k messages)
            sent = int((flood.communicate(timeout=60)[0] or "0").split()[0])
    assert sent > 1000  # the flood did run alongside
    result = check(run_dir)
    assert result.verdict is Verdict.OK, result
    topics = {m.topic.name for m in read_bag(run_dir)}
    assert "/flood" not in topics and topics <= set(contract.GRAPH_TOPICS)


def copy_without(
    run_dir: Path, dst: Path, topic: str = "", index: int = 0, chunk_size: int = 1 << 20
) -> None:
    """A copy of a run directory whose bag lacks the ``index``-th message of ``topic``
    (none if ``index`` is 0), rewritten with the mcap library: same schemas, channels,
    metadata records, in chunks of ``chunk_size`` bytes."""
    from mcap.writer import CompressionType, Writer

    shutil.copytree(run_dir, dst, ignore=shutil.ignore_patterns("*.mcap"))
    (src,) = run_dir.glob("*.mcap")
    with open(src, "rb") as f, open(dst / f"{dst.name}_0.mcap", "wb") as out:
        reader = make_reader(f)
        writer = Writer(out, compression=CompressionType.ZSTD, chunk_size=chunk_size)
        writer.start(profile="ros2", library="test")
        summary = reader.get_summary()
        ids = {}
        for sid, s in summary.schemas.items():
            ids[sid] = writer.register_schema(s.name, s.encoding, s.data)
        chans = {
            cid: writer.register_channel(c.topic, c.message_encoding, ids[c.schema_id], c.metadata)
            for cid, c in summary.channels.items()
        }
        for m in reader.iter_metadata():
            writer.add_metadata(m.name, m.metadata)
        seen = 0
        for _schema, channel, msg in reader.iter_messages(log_time_order=False):
            if channel.topic == topic:
                seen += 1
                if seen == index:
                    continue
            writer.add_message(chans[channel.id], msg.log_time, msg.data, msg.publish_time)
        writer.finish()
    retell_metadata(run_dir, dst, topic if index and seen >= index else "")


def retell_metadata(run_dir: Path, dst: Path, lost: str = "") -> None:
    """``run_dir``'s metadata.yaml as the copy ``dst`` needs it to be true (check holds it
    against the MCAP files): its one file renamed ``<dst>_0.mcap``, and one message fewer
    of topic ``lost`` (if given), as the recorder that lost it would have counted."""
    meta = yaml.safe_load((run_dir / "metadata.yaml").read_text())
    info = meta["rosbag2_bagfile_information"]
    (file,) = info["files"]
    file["path"] = f"{dst.name}_0.mcap"
    info["relative_file_paths"] = [file["path"]]
    if lost:
        info["message_count"] -= 1
        file["message_count"] -= 1
        for t in info["topics_with_message_count"]:
            if t["topic_metadata"]["name"] == lost:
                t["message_count"] -= 1
    (dst / "metadata.yaml").write_text(yaml.safe_dump(meta, sort_keys=False))


def test_bag_check_finds_one_lost_message_and_checks_a_campaign(recorded, tmp_path, capsys):
    from hopper_sim.recording.bag import main as bag_main

    campaign = tmp_path / "campaign"
    shutil.copytree(recorded, campaign / "trial_ok")
    (campaign / "trial_ok" / f"{recorded.name}_0.mcap").rename(
        campaign / "trial_ok" / "trial_ok_0.mcap"
    )
    retell_metadata(recorded, campaign / "trial_ok")
    copy_without(recorded, campaign / "trial_lossy", contract.TIP_STATE, 100)
    capsys.readouterr()
    assert bag_main(["check", str(campaign / "trial_ok")]) == 0
    assert capsys.readouterr().out.splitlines()[0] == "trial_ok: ok"
    assert bag_main(["check", str(campaign / "trial_lossy")]) == 1
    assert f"trial_lossy: lost lost {{'{contract.TIP_STATE}': 1}}" in capsys.readouterr().out
    assert bag_main(["check", str(campaign)]) == 1  # one lost run fails the campaign
    out = capsys.readouterr().out.splitlines()
    assert out == [
        "trial_lossy: lost lost {'/hopper/tip_state': 1}",
        "trial_ok: ok",
        "1 lost, 1 ok",
    ]


def test_bag_info_and_recover_command_lines(recorded, tmp_path, capsys):
    from hopper_sim.recording.bag import main as bag_main

    capsys.readouterr()
    assert bag_main(["info", str(recorded)]) == 0
    out = capsys.readouterr().out
    total = sum(1 for _ in read_bag(recorded))
    assert f"Messages:          {total}" in out and "complete" in out.splitlines()[-1]
    assert f"                   {contract.TF}: reliable, volatile" in out
    cut = tmp_path / "cut"
    copy_without(recorded, cut, chunk_size=32 * 1024)  # many chunks, whatever the flushes
    (mcap,) = cut.glob("*.mcap")
    with open(mcap, "rb") as f:  # a crash in the middle of writing the last chunk
        chunks = make_reader(f).get_summary().chunk_indexes
    assert len(chunks) >= 3
    last = max(chunks, key=lambda c: c.chunk_start_offset)
    mcap.write_bytes(mcap.read_bytes()[: last.chunk_start_offset + last.chunk_length // 2])
    assert bag_main(["info", str(cut)]) == 1  # readable but damaged
    capsys.readouterr()
    assert bag_main(["recover", str(cut), "--out", str(tmp_path / "fixed")]) == 0
    got = int(capsys.readouterr().out.split()[1])
    assert 0 < got < total
    assert bag_main(["info", str(tmp_path / "fixed")]) == 0
    assert f"Messages:          {got}" in capsys.readouterr().out
    assert bag_main(["recover", str(cut), "--out", str(tmp_path / "fixed")]) == 2  # exists


ROSBAG2_FIELDS = ["Files", "Bag size", "Storage id", "ROS Distro", "Duration", "Start", "End",
                  "Messages", "Topic information", "Service", "Service information"]  # fmt: skip


def test_bag_info_prints_ros2_bag_infos_fields_and_layout(recorded, capsys):
    """A recorded trial's ``hopper-bag info`` as ``ros2 bag info`` prints it (Jazzy's
    format_bag_meta_data): a blank line, its fields in its order, values at column 19,
    one ``Topic: T | Type: ... | Count: N | Serialization Format: cdr`` line per topic of
    metadata.yaml with its count; ``-t`` the names alone."""
    from hopper_sim.recording.bag import main as bag_main

    meta = yaml.safe_load((recorded / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    capsys.readouterr()
    assert bag_main(["info", str(recorded)]) == 0
    lines = capsys.readouterr().out.split("\n")
    assert lines[0] == ""
    block = lines[1 : lines.index("", 1)]
    fields = [ln.split(":", 1)[0] for ln in block if not ln.startswith(" ")]
    assert fields == ROSBAG2_FIELDS, block
    assert all(ln[19] != " " for ln in block if not ln.startswith("Service information")), block
    value = {ln.split(":", 1)[0]: ln[19:] for ln in block if not ln.startswith(" ")}
    assert value["Files"] == meta["relative_file_paths"][0]
    assert value["Storage id"] == "mcap" and value["ROS Distro"] == "jazzy"
    assert value["Messages"] == str(meta["message_count"]) and value["Service"] == "0"
    assert re.fullmatch(r"\d+\.\d{9}s", value["Duration"]), value["Duration"]
    assert re.fullmatch(r"\w{3} [ \d]\d \d{4} \d\d:\d\d:\d\d\.\d{9} \(\d+\.\d{9}\)", value["End"])
    assert re.fullmatch(r"\d+(\.\d)? (B|KiB|MiB|GiB)", value["Bag size"]), value["Bag size"]
    at = block.index(next(ln for ln in block if ln.startswith("Topic information:")))
    rows = [ln[19:] for ln in block[at : block.index(f"Service:           {value['Service']}")]]
    want = sorted(
        (t["topic_metadata"]["name"], t["topic_metadata"]["type"], t["message_count"])
        for t in meta["topics_with_message_count"]
    )
    assert rows == [f"Topic: {n} | Type: {t} | Count: {c} | Serialization Format: cdr"
                    for n, t, c in want]  # fmt: skip
    assert block[at + 1].startswith(" " * 19 + "Topic: ")
    assert bag_main(["info", "-t", str(recorded)]) == 0
    assert capsys.readouterr().out.split() == [n for n, _t, _c in want]


def test_replay_paces_by_rate_publishes_clock_and_keeps_the_recorded_qos(recorded, graph, ros):
    """--rate 2 plays the 3 s bag in ~1.5 s of wall time; --clock 50 publishes the bag's
    time at least 50 times a wall second (and at each message's time); each topic is
    offered with the QoS it was recorded with."""
    arrivals: list[tuple[float, int]] = []  # (wall time of receipt, reading stamp)
    clocks = ros.collect(Clock, contract.CLOCK, 1000)  # ~130 a wall second
    replayed = (contract.GOAL_DISTANCE, contract.TRIAL_STATUS)

    def on_goal(msg):
        arrivals.append((time.monotonic(), stamp_ns(msg.header.stamp)))

    ros.node.create_subscription(GoalDistance, contract.GOAL_DISTANCE, on_goal, qos.CONTROL)
    replay = graph.start_module(
        "replay",
        "hopper_sim.recording.replay",
        [str(recorded), "--topics", *replayed, "--rate", "2", "--clock", "50",
         "--wait-for", contract.GOAL_DISTANCE],
    )  # fmt: skip
    offered = wait_for(
        lambda: ros.node.get_publishers_info_by_topic(contract.TRIAL_STATUS), 30, "the replay"
    )
    assert offered[0].qos_profile.durability.name == "TRANSIENT_LOCAL"  # as recorded
    wait_for(lambda: replay.returncode() is not None, 60, "the replay to end")
    assert replay.returncode() == 0, replay.log_tail()
    logged = logged_goal_readings(recorded)
    played = [m.log_time_ns for m in read_bag(recorded) if m.topic.name in replayed]
    n = len(logged)
    wait_for(lambda: len(arrivals) >= n, 10, "every reading")
    (t0, s0), (t1, s1) = arrivals[0], arrivals[n - 1]
    assert (s0, s1) == (logged[0][1], logged[-1][1]) and s1 - s0 == round(DURATION_S * 1e9)
    # paced by the bag's log times / rate, not by the stamps (they differ: see
    # logged_goal_readings)
    span_s = (logged[-1][0] - logged[0][0]) * 1e-9
    assert t1 - t0 == pytest.approx(span_s / 2, abs=0.3)
    ticks = [stamp_ns(c.clock) for c in clocks if c.clock.sec or c.clock.nanosec]
    assert ticks == sorted(ticks) and ticks[-1] == played[-1]
    assert set(played) - {0} <= set(ticks)  # one at each played message's own time
    steps = np.diff(ticks) * 1e-9
    # at least 50 ticks a wall second (2 / 50 s of bag time at rate 2), and one at each
    # played message's own time besides
    assert np.percentile(steps, 99) <= 1.5 * 2 / 50, np.max(steps)


def raw_messages(bag) -> dict[str, list]:
    """Every message of the bag decoded by rosbags from the bag's own schemas (an
    independent reader: none of hopper's code), by topic, in log-time order."""
    from rosbags.rosbag2 import Reader
    from rosbags.typesys import Stores, get_types_from_msg, get_typestore

    store, out = get_typestore(Stores.EMPTY), defaultdict(list)
    with Reader(bag) as r:
        types = {}
        for c in r.connections:
            types.update(get_types_from_msg(c.msgdef.data, c.msgtype))
        store.register(types)
        for c, _t, raw in r.messages():
            out[c.topic].append(store.deserialize_cdr(raw, c.msgtype))
    return out


def _ns(msg) -> int:
    return msg.header.stamp.sec * 10**9 + msg.header.stamp.nanosec


def test_live_metrics_against_an_oracle_from_the_raw_bag(recorded):
    """The recorder's last TrialMetrics against numbers recomputed here from the raw
    GoalDistance and AsmState messages (a re-sent reading counted once, nothing after the
    trial's end), not through hopper's TrialMetrics."""
    raw = raw_messages(recorded)
    end = next(_ns(s) for s in raw[contract.TRIAL_STATUS] if s.phase == TrialStatus.PHASE_FINISHED)
    readings = {}
    for g in raw[contract.GOAL_DISTANCE]:
        readings.setdefault(_ns(g), g.distance_m)
    d = [readings[t] for t in sorted(readings) if t <= end]
    basins = {}
    for a in raw[contract.ASM_STATE]:
        basins.setdefault(_ns(a), a.nearest_attractor)
    seq = [basins[t] for t in sorted(basins) if t < end]
    switches = sum(1 for a, b in zip(seq, seq[1:], strict=False) if a != b)
    live = raw[contract.TRIAL_METRICS][-1]
    assert live.readings == len(d) == round(DURATION_S / 0.05) + 1
    assert live.mean_distance_m == pytest.approx(sum(d) / len(d), rel=1e-12)
    assert live.min_distance_m == min(d) and live.distance_m == d[-1]
    assert live.switches == switches and not live.unstable


def test_lockstep_applies_each_command_over_the_period_it_answers(recorded):
    """RotorState at t_k+1 shows the command stamped t_k, for every step; every reading
    the simulator acted on got exactly one command, stamped with it."""
    raw = raw_messages(recorded)
    commands = {_ns(c): c.omega_rad_s for c in raw[contract.ROTOR_COMMAND]}
    rotor = {_ns(r): r.commanded_omega_rad_s for r in raw[contract.ROTOR_STATE]}
    readings = sorted({_ns(g) for g in raw[contract.GOAL_DISTANCE]})
    period = 50_000_000
    stamps = [_ns(c) for c in raw[contract.ROTOR_COMMAND]]
    assert len(stamps) == len(set(stamps))  # one command a reading (none was re-sent)
    assert set(readings[:-1]) <= set(stamps) <= set(readings)  # the last may come after the end
    assert rotor[0] == 0.0  # nothing applied before the first command
    for t in readings[:-1]:
        assert rotor[t + period] == commands[t], t
