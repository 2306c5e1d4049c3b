"""Watching a trial: /joint_states, /tf and /tf_static from the simulator, the Foxglove
bridge read by a real WebSocket client (live and from a replay), and a video of the bag."""

from __future__ import annotations

import json
import shutil
import signal
import subprocess
import time
from collections import Counter
from pathlib import Path

import imageio.v2 as imageio
import numpy as np
import pytest
import yaml
from conftest import wait_for
from foxglove_client import NonReader, decoder, subscribe_unknown, watch
from process_helpers import run_to_end

from hopper_sim.common import contract
from hopper_sim.launch.trial_runner import TrialSpec, write_params
from hopper_sim.recording.bag_reader import read_bag
from hopper_sim.viewing.cli import main as render_main

UPSTREAM_TF_HASH = "RIHS01_e369d0f05a23ae52508854b66f6aa0437f3449d652e8cbf22d5abe85d020f087"
MOVING_FRAMES = {"foot", *(f"seg{i}" for i in range(1, 9)), "rotor"}
JOINTS = ["J_p1", "J_y1", "J_p2", "J_y2", "J_p3", "J_y3", "J_p4", "J_y4", "rotor_joint"]
VIEWED = [contract.JOINT_STATES, contract.TF, contract.TF_STATIC, contract.ROBOT_DESCRIPTION]
DURATION_S = 6.0
WANT = {contract.JOINT_STATES: 50, contract.TF: 50, contract.ROBOT_DESCRIPTION: 1,
        contract.TF_STATIC: 1}  # fmt: skip  # what the live client waits for


def read_port(path: Path) -> int:
    return int(wait_for(lambda: path.exists() and path.read_text().strip(), 60, "the port"))


@pytest.fixture(scope="module")
def live(tmp_path_factory):
    """A real-time trial (constant 42.5 rad/s) with the bridge, watched from its start by a
    WebSocket client that connects after the URDF was sent; the run directory and what
    the client saw."""
    base = tmp_path_factory.mktemp("view")
    port_file = base / "port"
    spec = TrialSpec(
        run_dir=base / "trial",
        controller="constant",
        foxglove=True,
        overrides={
            # real time does not wait for a controller: the trial starts once the constant
            # controller takes the readings, so the rotor turns from the first period, not
            # after a controller slow to start (seen: a view's first 1 s with the rotor still)
            "sim": {
                "duration_s": DURATION_S,
                "mode": "realtime",
                "wait_for_nodes": [contract.CONSTANT_NODE],
                "wait_for_topics": [contract.GOAL_DISTANCE],
            },
            "constant": {"omega_rad_s": 42.5},
            "foxglove": {"port": 0, "port_file": str(port_file)},
        },
    )
    codes, session = run_to_end(
        spec, during=lambda: watch(read_port(port_file), VIEWED, WANT, timeout_s=40)
    )
    assert codes == {"recorder": 0, "foxglove": 0, "constant": 0, "sim": 0}, codes
    return spec.run_dir, session


def seen(run_dir: Path, s) -> str:
    """What the client got and the bridge's log, for a failure's message."""
    counts = {t: len(m) for t, m in s.messages.items()}
    log = (run_dir / "logs" / "foxglove.log").read_text(errors="replace")
    return f"client saw {counts}, channels {sorted(s.channels)}\nbridge log:\n{log}"


def test_the_live_view_advertises_the_graph_and_decodes_with_its_own_schemas(live):
    run_dir, s = live
    got = {t: len(s.messages[t]) for t in VIEWED}
    assert all(got[t] >= n for t, n in WANT.items()), seen(run_dir, s)
    assert "time" in s.server_info["capabilities"] and s.times  # sim time broadcast
    assert set(contract.SIM_TOPICS) <= set(s.channels)
    # the graph's channels are made before the server starts, with the contract's types
    assert {t: s.channels[t]["schemaName"] for t in contract.GRAPH_TOPICS} == contract.TOPIC_TYPES
    assert s.channels[contract.TF]["schemaName"] == "tf2_msgs/msg/TFMessage"
    joints = [decoder(s.channels[contract.JOINT_STATES])(p) for _, p in s.messages["/joint_states"]]
    assert len(joints) >= 50 and all(list(j.name) == JOINTS for j in joints)
    assert all(len(j.position) == len(j.velocity) == len(j.effort) == 9 for j in joints)
    rotor = [j.position[-1] for j in joints]
    assert max(rotor) - min(rotor) > 1.0  # the rotor turns at 42.5 rad/s
    tf = [decoder(s.channels[contract.TF])(p) for _, p in s.messages[contract.TF]]
    assert all({t.child_frame_id for t in m.transforms} == MOVING_FRAMES for m in tf)
    world = [t for m in tf for t in m.transforms if t.header.frame_id == "world"]
    assert {t.child_frame_id for t in world} == {"foot"}
    static = decoder(s.channels[contract.TF_STATIC])(s.messages[contract.TF_STATIC][0][1])
    assert [(t.header.frame_id, t.child_frame_id) for t in static.transforms] == [("seg8", "motor")]
    urdf = decoder(s.channels[contract.ROBOT_DESCRIPTION])(
        s.messages[contract.ROBOT_DESCRIPTION][0][1]
    )
    assert "<robot name=" in urdf.data  # sent again to a viewer that came after it
    stamps = [t.header.stamp.sec * 10**9 + t.header.stamp.nanosec for m in tf for t in m.transforms]
    assert max(stamps) <= DURATION_S * 1e9  # sim time, not wall time


def test_the_bag_holds_the_state_topics_complete_with_the_upstream_tf_type(live):
    run_dir, _ = live
    counts = Counter(m.topic.name for m in read_bag(run_dir))
    n_states = round(DURATION_S * 50)  # state_rate_hz = 50 (sim_node.yaml), real-time mode
    assert counts[contract.JOINT_STATES] == counts[contract.TF] == n_states
    assert counts[contract.TF_STATIC] == counts[contract.ROBOT_DESCRIPTION] == 1
    meta = yaml.safe_load((run_dir / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    hashes = {
        t["topic_metadata"]["name"]: t["topic_metadata"]["type_description_hash"]
        for t in meta["topics_with_message_count"]
    }
    assert hashes[contract.TF] == hashes[contract.TF_STATIC] == UPSTREAM_TF_HASH
    types = {t["topic_metadata"]["name"]: t["topic_metadata"]["type"] for t in
             meta["topics_with_message_count"]}  # fmt: skip
    assert types == {t: contract.TOPIC_TYPES[t] for t in types}  # the contract's types
    # real-time mode paced the trial by the wall clock (real_time_factor 1)
    timing = yaml.safe_load((run_dir / "logs" / "sim_timing.yaml").read_text())
    assert timing["trial_wall_s"] == pytest.approx(DURATION_S, abs=0.5)


def test_a_replay_drives_the_live_view(live, graph, tmp_path):
    run_dir, _ = live
    port_file = tmp_path / "port"
    params = write_params("foxglove", tmp_path, {"port": 0, "port_file": str(port_file)})
    graph.start_module(
        "foxglove", "hopper_sim.nodes.foxglove_bridge", ["--ros-args", "--params-file", str(params)]
    )
    port = read_port(port_file)
    graph.start_module(
        "replay",
        "hopper_sim.recording.replay",
        [str(run_dir), "--rate", "2", "--wait-for", contract.JOINT_STATES, contract.TF],
    )
    s = watch(port, VIEWED, {contract.JOINT_STATES: 100, contract.TF: 100}, timeout_s=60)
    joints = [decoder(s.channels[contract.JOINT_STATES])(p) for _, p in s.messages["/joint_states"]]
    assert len(joints) >= 100 and list(joints[0].name) == JOINTS


def test_a_video_of_the_bag(live, tmp_path, capsys):
    run_dir, _ = live
    out = tmp_path / "trial.mp4"
    assert render_main([str(run_dir), "--out", str(out), "--speed", "2", "--fps", "10",
                        "--width", "320", "--height", "240"]) == 0  # fmt: skip
    frames = [f for f in imageio.get_reader(out)]
    assert len(frames) == round(DURATION_S / 2 * 10) - 1 + 1  # t = 0, 0.2, .. <= last state
    view = slice(0, 240)  # the 3D view above the strip
    first, last = frames[0][view].astype(int), frames[-1][view].astype(int)
    assert np.abs(first - last).mean() > 2.0  # the robot moved, the camera followed
    capsys.readouterr()
    assert render_main([str(tmp_path), "--out", str(tmp_path / "x.mp4")]) == 2  # no bag here
    err = capsys.readouterr().err
    assert err.startswith("hopper-render: ") and err.count("\n") == 1, err
    assert not (tmp_path / "x.mp4").exists()


JS_DIR = Path(__file__).resolve().parents[1] / "foxglove_js"


def test_foxglove_javascript_readers_decode_every_message(live):
    """Foxglove's own readers (@mcap/core indexed and stream, @foxglove/rosmsg,
    @foxglove/rosmsg2-serialization) against metadata.yaml's counts."""
    if shutil.which("node") is None:
        pytest.skip("Node.js is not installed (README: make check-foxglove)")
    assert (JS_DIR / "node_modules").is_dir(), "run: make foxglove-js (npm ci in tests/foxglove_js)"
    run_dir, _ = live
    files = sorted(str(p) for p in run_dir.glob("*.mcap"))
    out = subprocess.run(
        ["node", str(JS_DIR / "check_bag.mjs"), *files], capture_output=True, text=True, timeout=120
    )
    assert out.returncode == 0, out.stderr
    seen = json.loads(out.stdout)
    assert seen["errors"] == []
    meta = yaml.safe_load((run_dir / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    want = {
        t["topic_metadata"]["name"]: t["message_count"] for t in meta["topics_with_message_count"]
    }
    assert seen["indexed"] == seen["stream"] == want
    tf = seen["sample"][contract.TF]["transforms"]
    assert {t["child_frame_id"] for t in tf} == MOVING_FRAMES
    assert seen["sample"][contract.JOINT_STATES]["name"] == JOINTS


def start_bridge(graph, tmp_path: Path):
    """The bridge alone on the test graph's domain, on a free port of 127.0.0.1."""
    port_file = tmp_path / "port"
    params = write_params("foxglove", tmp_path, {"port": 0, "port_file": str(port_file)})
    node = graph.start_module(
        "foxglove", contract.ROLES["foxglove"].module, ["--ros-args", "--params-file", str(params)]
    )
    return node, read_port(port_file)


def test_requests_naming_unknown_channels_do_not_fill_the_bridges_log(graph, tmp_path):
    """20 subscribes of 10,000 unknown channel ids each (the SDK logs a line per id: 730 KB
    a request): the SDK's lines stay within its rate limit, the rest are counted, and the
    bridge serves on and stops cleanly."""
    from hopper_sim.viewing.foxglove_relay import LOG_BURST, LOG_PER_S

    t0 = time.monotonic()
    node, port = start_bridge(graph, tmp_path)
    replies = subscribe_unknown(port, rounds=20, ids=10_000)
    assert replies > 0  # the server answered (and logged) them
    log = node.log_path.read_text()
    lines = [ln for ln in log.splitlines() if "unknown channel" in ln]
    assert len(lines) <= LOG_BURST + LOG_PER_S * (time.monotonic() - t0) + 1, len(lines)
    assert len(log) < 50_000 and "more lines not shown" in log, len(log)
    assert node.returncode() is None
    assert graph.stop_node(node) == 0, node.log_tail()


def test_a_viewer_that_stops_reading_does_not_hold_the_bridges_stop(graph, ros, tmp_path):
    """A client subscribed to /tf (10 KB messages, ~1000 a second) that never reads: once
    its receive window and the server's send queue are full and the SDK's per-client
    queue (1024 messages) is three times over, SIGTERM still ends the bridge, exit 0,
    within a deadline (before, the SDK's stop waited for that client: SIGKILL)."""
    import threading

    from geometry_msgs.msg import TransformStamped
    from tf2_msgs.msg import TFMessage

    from hopper_sim.ros import qos
    from hopper_sim.viewing.foxglove_relay import STOP_WAIT_S

    node, port = start_bridge(graph, tmp_path)
    pub = ros.publisher(TFMessage, contract.TF, qos.STREAM)
    frames = [TransformStamped(child_frame_id=f"f{i:04d}") for i in range(200)]
    msg, stop, sent = TFMessage(transforms=frames), threading.Event(), [0]

    def feed():
        while not stop.is_set():
            pub.publish(msg)
            sent[0] += 1
            stop.wait(0.001)

    feeder = threading.Thread(target=feed, daemon=True)
    feeder.start()
    viewer = NonReader(port, contract.TF)
    try:
        wait_for(lambda: viewer.unread_bytes() >= 64 * 1024, 30, "the viewer's window to fill")
        wait_for(lambda: viewer.server_backlog_bytes() >= 2 * 2**20, 30, "the server's queue")
        n0 = sent[0]
        wait_for(lambda: sent[0] >= n0 + 3 * 1024, 60, "the SDK's client queue full")
        t0 = time.monotonic()
        node.popen.send_signal(signal.SIGTERM)
        wait_for(lambda: node.returncode() is not None, STOP_WAIT_S + 8, "the bridge to stop")
        stopped_s = time.monotonic() - t0
    finally:
        stop.set()
        feeder.join()
        viewer.close()
    assert node.returncode() == 0, node.log_tail()
    assert "a viewer stopped reading" in node.log_path.read_text()
    print(f"bridge stopped {stopped_s:.2f} s after SIGTERM with a non-reading viewer")
