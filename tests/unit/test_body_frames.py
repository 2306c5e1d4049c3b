"""The body's frames and joint states against PyBullet's own link poses and an independent
URDF parser; the upstream TF type; the video's frame times (no ROS graph)."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np
import pybullet as pb
import pytest
from urdf_parser_py.urdf import URDF

from hopper_sim.body.body_state import BodyFrames
from hopper_sim.body.physics import HopperPhysics
from hopper_sim.body.robot_params import load_robot_params
from hopper_sim.viewing.video import Motion, VideoError, VideoOptions, frame_times

# tf2_msgs/msg/TFMessage of ROS 2 Jazzy, as its generated code states it upstream
UPSTREAM_TF_HASH = "RIHS01_e369d0f05a23ae52508854b66f6aa0437f3449d652e8cbf22d5abe85d020f087"


@pytest.fixture(scope="module")
def moving():
    """The body 0.25 s into a run at 42.5 rad/s, its frames reader."""
    ph = HopperPhysics(load_robot_params(), 0.0005)
    ph.settle(0.5, 0.2)
    ph.set_rotor_omega(42.5)
    ph.step(500)
    yield ph, BodyFrames(ph)
    ph.close()


def test_the_built_tf_message_has_the_upstream_type_hash():
    share = Path(sys.prefix) / "share" / "tf2_msgs" / "msg" / "TFMessage.json"
    hashes = json.loads(share.read_text())["type_hashes"]
    assert hashes[0] == {"type_name": "tf2_msgs/msg/TFMessage", "hash_string": UPSTREAM_TF_HASH}


def test_joint_states_and_frames_match_an_independent_urdf_parser(moving):
    ph, frames = moving
    robot = URDF.from_xml_string(ph.urdf_text)
    movable = [j for j in robot.joints if j.type != "fixed"]
    assert robot.get_root() == "foot"
    assert frames.joint_names == [j.name for j in movable]
    state = frames.capture(0)
    pairs = [(f.parent, f.child) for f in state.frames]
    assert pairs == [("world", "foot"), *((j.parent, j.child) for j in movable)]
    assert pairs == frames.frame_pairs  # the TF template is built from these
    (fixed,) = [j for j in robot.joints if j.type == "fixed"]
    (static,) = frames.static_frames()
    assert (static.parent, static.child) == (fixed.parent, fixed.child)
    assert np.allclose(static.xyz, fixed.origin.xyz, atol=1e-12)
    assert np.allclose(pb.getEulerFromQuaternion(static.quat), fixed.origin.rpy, atol=1e-9)


def test_the_frame_chain_composes_to_pybullets_own_link_poses(moving):
    ph, frames = moving
    state = frames.capture(0)
    tree = {f.child: f for f in [*state.frames, *frames.static_frames()]}
    world = {name: (pos, quat) for name, pos, quat in ph.link_poses()}

    def compose(link):
        f = tree[link]
        if f.parent == "world":
            return f.xyz, f.quat
        return pb.multiplyTransforms(*compose(f.parent), f.xyz, f.quat)

    for link in ("seg4", "seg8", "motor", "rotor"):
        pos, quat = compose(link)
        assert np.allclose(pos, world[link][0], atol=2e-6), link
        assert abs(abs(np.dot(quat, world[link][1])) - 1.0) < 1e-6, link
    # the effort is the spring torque -k q - c qdot on the beam joints
    k, c = ph.spring_k[0], ph.damping
    assert state.effort[0] == pytest.approx(-k * state.position[0] - c * state.velocity[0])
    assert abs(state.velocity[-1] - 42.5) < 5.0  # the rotor's speed


def test_frame_times_cover_the_window_at_speed_over_fps():
    m = Motion(urdf="x", t=[0.02 * i for i in range(1, 251)])  # 0.02 .. 5 s
    t = frame_times(m, VideoOptions(Path("v.mp4"), speed=2.0, fps=10))
    assert t[0] == pytest.approx(0.02) and np.allclose(np.diff(t), 0.2)
    assert t[-1] <= 5.0 < t[-1] + 0.2
    part = frame_times(m, VideoOptions(Path("v.mp4"), speed=1.0, fps=10, start_s=1, end_s=2))
    assert part[0] == 1.0 and part[-1] == pytest.approx(2.0) and len(part) == 11
    with pytest.raises(VideoError):
        frame_times(m, VideoOptions(Path("v.mp4"), start_s=9.0))
