"""A video of a recorded trial, from its bag alone (no ROS graph, no rclpy).

The robot is the bag's own URDF (``/robot_description``) posed at each frame from the
recorded ``/tf`` (``world`` -> ``foot``) and ``/joint_states``, drawn by PyBullet's
offscreen renderer with a camera that follows the foot; the goal is a green post; under
the view a strip of omega(t) (commanded, ``/hopper/rotor_state``) and d(t)
(``/hopper/goal_distance``) with a cursor at the frame's time. Written with imageio
(``.mp4`` through imageio-ffmpeg, or ``.gif``).

``hopper-render BAG --out trial.mp4 [--speed 10] [--start S] [--end S]``.
"""

from __future__ import annotations

import math
import os
import tempfile
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pybullet as pb

from hopper_sim.analysis.trials import decoded_messages
from hopper_sim.common import contract
from hopper_sim.common.ros_time import stamp_s
from hopper_sim.recording.bag_reader import ReadReport

GOAL_RGBA = (0.1, 0.7, 0.2, 1.0)
STRIP_HEIGHT_PX = 160  # the omega(t) / d(t) strip under the 3D view


class VideoError(ValueError):
    """The bag cannot make a video (nothing to pose the robot from, an empty window)."""


@dataclass(frozen=True)
class VideoOptions:
    """out: ``.mp4`` or ``.gif``; speed: sim seconds per video second; fps: frames per
    video second; start_s / end_s: the sim-time window (s; None: the whole trial);
    width / height: the 3D view (px; the strip adds ``STRIP_HEIGHT_PX``); camera_distance_m
    and camera_yaw_deg / camera_pitch_deg: the follow camera."""

    out: Path
    speed: float = 10.0
    fps: int = 25
    start_s: float | None = None
    end_s: float | None = None
    width: int = 640
    height: int = 480
    camera_distance_m: float = 0.9
    camera_yaw_deg: float = -120.0
    camera_pitch_deg: float = -30.0


@dataclass
class Motion:
    """What a video needs of a trial: the URDF, poses and joint angles at the state
    stamps (s), and the control signals."""

    urdf: str = ""
    t: list[float] = field(default_factory=list)
    foot: list[tuple] = field(default_factory=list)  # (xyz, quaternion xyzw) world -> foot
    joints: list[dict[str, float]] = field(default_factory=list)
    goal: tuple[float, float] | None = None
    t_d: list[float] = field(default_factory=list)
    d: list[float] = field(default_factory=list)
    t_w: list[float] = field(default_factory=list)
    omega: list[float] = field(default_factory=list)


def load_motion(bag: str | Path, report: ReadReport | None = None) -> Motion:
    """Read a trial's motion from its bag (VideoError if it holds no URDF or no state);
    ``report``, if given, is the reader's report of it."""
    wanted = {contract.ROBOT_DESCRIPTION, contract.TF, contract.JOINT_STATES,
              contract.GOAL_DISTANCE, contract.ROTOR_STATE}  # fmt: skip
    report = report if report is not None else ReadReport()
    m, feet, joints = Motion(), {}, {}
    for topic, msg in decoded_messages(bag, wanted, report):
        if topic == contract.ROBOT_DESCRIPTION:
            m.urdf = msg.data
        elif topic == contract.TF:
            for tr in msg.transforms:
                if tr.child_frame_id == "foot":
                    p, q = tr.transform.translation, tr.transform.rotation
                    feet[stamp_s(tr.header.stamp)] = ((p.x, p.y, p.z), (q.x, q.y, q.z, q.w))
        elif topic == contract.JOINT_STATES:
            joints[stamp_s(msg.header.stamp)] = dict(zip(msg.name, msg.position, strict=True))
        elif topic == contract.GOAL_DISTANCE:
            m.goal = (msg.goal.x, msg.goal.y)
            m.t_d.append(stamp_s(msg.header.stamp))
            m.d.append(msg.distance_m)
        elif topic == contract.ROTOR_STATE:
            m.t_w.append(stamp_s(msg.header.stamp))
            m.omega.append(msg.commanded_omega_rad_s)
    m.t = sorted(set(feet) & set(joints))
    m.foot = [feet[t] for t in m.t]
    m.joints = [joints[t] for t in m.t]
    if not m.urdf or not m.t:
        missing = "no /robot_description" if not m.urdf else "no /tf with /joint_states"
        raise VideoError(f"{bag}: {missing} to pose the robot from ({report.describe()})")
    return m


def frame_times(motion: Motion, opts: VideoOptions) -> np.ndarray:
    """Sim times (s) of the video's frames: one every speed / fps seconds of the window."""
    start = motion.t[0] if opts.start_s is None else max(opts.start_s, motion.t[0])
    end = motion.t[-1] if opts.end_s is None else min(opts.end_s, motion.t[-1])
    if end < start:
        raise VideoError(f"the window [{start:g}, {end:g}] s holds no recorded state")
    step = opts.speed / opts.fps
    return start + step * np.arange(int(math.floor((end - start) / step + 1e-9)) + 1)


class Scene:
    """A PyBullet DIRECT client holding the bag's robot, a ground and the goal."""

    def __init__(self, motion: Motion):
        import pybullet_data

        c = self.cid = pb.connect(pb.DIRECT)
        pb.setAdditionalSearchPath(pybullet_data.getDataPath(), physicsClientId=c)
        pb.loadURDF("plane.urdf", physicsClientId=c)  # a checkered ground: motion shows
        with tempfile.NamedTemporaryFile("w", suffix=".urdf", delete=False) as f:
            f.write(motion.urdf)
        try:
            self.body = pb.loadURDF(f.name, flags=pb.URDF_USE_INERTIA_FROM_FILE, physicsClientId=c)
        finally:
            os.unlink(f.name)
        info = [pb.getJointInfo(self.body, j, physicsClientId=c) for j in
                range(pb.getNumJoints(self.body, physicsClientId=c))]  # fmt: skip
        self.joint_index = {i[1].decode(): i[0] for i in info}
        dyn = pb.getDynamicsInfo(self.body, -1, physicsClientId=c)
        self.inertial = (dyn[3], dyn[4])  # PyBullet's base pose is the inertial frame's
        if motion.goal is not None:
            post = pb.createVisualShape(
                pb.GEOM_CYLINDER, radius=0.03, length=0.3, rgbaColor=GOAL_RGBA, physicsClientId=c
            )
            pb.createMultiBody(0, -1, post, (*motion.goal, 0.15), physicsClientId=c)

    def pose(self, foot: tuple, joints: dict[str, float]) -> None:
        pos, orn = pb.multiplyTransforms(*foot, *self.inertial)
        pb.resetBasePositionAndOrientation(self.body, pos, orn, physicsClientId=self.cid)
        for name, q in joints.items():
            if name in self.joint_index:
                pb.resetJointState(self.body, self.joint_index[name], q, physicsClientId=self.cid)

    def image(self, target, opts: VideoOptions) -> np.ndarray:
        view = pb.computeViewMatrixFromYawPitchRoll(
            target, opts.camera_distance_m, opts.camera_yaw_deg, opts.camera_pitch_deg, 0, 2
        )
        proj = pb.computeProjectionMatrixFOV(45, opts.width / opts.height, 0.05, 10.0)
        _, _, rgba, _, _ = pb.getCameraImage(
            opts.width, opts.height, view, proj, renderer=pb.ER_TINY_RENDERER,
            physicsClientId=self.cid,
        )  # fmt: skip
        return np.reshape(np.asarray(rgba, dtype=np.uint8), (opts.height, opts.width, 4))[..., :3]

    def close(self) -> None:
        pb.disconnect(self.cid)


class Strip:
    """omega(t) and d(t) over the video's window, drawn once; a cursor per frame."""

    def __init__(self, motion: Motion, t0: float, t1: float, width: int):
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        dpi = 100
        fig, ax = plt.subplots(figsize=(width / dpi, STRIP_HEIGHT_PX / dpi), dpi=dpi)
        ax.plot(motion.t_w, motion.omega, color="tab:red", lw=1)
        ax.set_ylabel("omega (rad/s)", color="tab:red", fontsize=7)
        ax2 = ax.twinx()
        ax2.plot(motion.t_d, motion.d, color="tab:blue", lw=1)
        ax2.set_ylabel("d (m)", color="tab:blue", fontsize=7)
        ax.set_xlim(t0, max(t1, t0 + 1e-3))
        ax.set_xlabel("sim time (s)", fontsize=7)
        for a in (ax, ax2):
            a.tick_params(labelsize=6)
        fig.tight_layout(pad=0.3)
        fig.canvas.draw()
        self.image = np.asarray(fig.canvas.buffer_rgba())[..., :3].copy()
        self._x = ax.transData
        bbox = ax.get_window_extent()
        h = self.image.shape[0]
        self._rows = slice(int(h - bbox.y1), int(h - bbox.y0))
        plt.close(fig)

    def at(self, t: float) -> np.ndarray:
        out = self.image.copy()
        x = int(round(self._x.transform((t, 0.0))[0]))
        out[self._rows, max(0, x - 1) : x + 1] = (0, 0, 0)
        return out


def render_bag(
    bag: str | Path,
    opts: VideoOptions,
    progress: bool = False,
    on_read: Callable[[ReadReport], None] | None = None,
) -> int:
    """Write the video of the trial in ``bag``; returns the number of frames.
    VideoError when the bag cannot make one; nothing is written then. ``on_read`` is
    given the reader's report once the bag is read, before the frames are drawn (the
    caller's warnings come then, not after minutes of rendering)."""
    import imageio.v2 as imageio
    from tqdm import tqdm

    suffix = opts.out.suffix.lower()
    if suffix not in (".mp4", ".gif"):
        raise VideoError(f"{opts.out}: the video must be a .mp4 or .gif file")
    report = ReadReport()
    motion = load_motion(bag, report)
    if on_read is not None:
        on_read(report)
    times = frame_times(motion, opts)
    scene = Scene(motion)
    strip = Strip(motion, float(times[0]), float(times[-1]), opts.width)
    stamps = np.asarray(motion.t)
    kwargs = {"fps": opts.fps, "macro_block_size": 16} if suffix == ".mp4" else {
        "duration": 1000.0 / opts.fps, "loop": 0}  # fmt: skip
    opts.out.parent.mkdir(parents=True, exist_ok=True)
    try:
        with imageio.get_writer(opts.out, **kwargs) as writer:
            # disable=None: a bar on a terminal only, quiet into a pipe or a log
            bar = tqdm(times, desc="frames", unit="frame", disable=None if progress else True)
            for t in bar:
                i = max(0, int(np.searchsorted(stamps, t, side="right")) - 1)
                scene.pose(motion.foot[i], motion.joints[i])
                view = scene.image(motion.foot[i][0], opts)
                writer.append_data(np.vstack([view, strip.at(float(t))]))
    finally:
        scene.close()
    return len(times)
