"""The body's joint states and frame tree at one instant (no rclpy): what the sim node
publishes on ``/joint_states`` and ``/tf`` / ``/tf_static``, and what a video of a trial
is drawn from.

Frames are the URDF's links (``foot`` is the base link, then ``seg1`` .. ``seg8``,
``motor``, ``rotor``) under a fixed ``world`` frame (REP 105's world-fixed frame; z up,
REP 103). Each movable joint gives one transform parent -> child, exactly as
``robot_state_publisher`` would from the joint states, and the free-floating foot one
``world`` -> ``foot``; the fixed joint (beam tip -> motor) is static.
"""

from __future__ import annotations

from dataclasses import dataclass

from hopper_sim.body.physics import HopperPhysics
from hopper_sim.body.robot_description import segment_lengths_m, tip_joint_pitch_rad
from hopper_sim.common.contract import WORLD_FRAME
from hopper_sim.common.lazy_pybullet import pb

BASE_FRAME = "foot"


@dataclass(frozen=True)
class Frame:
    """One transform: ``child``'s frame in ``parent``'s (m; quaternion x, y, z, w)."""

    parent: str
    child: str
    xyz: tuple[float, float, float]
    quat: tuple[float, float, float, float]


@dataclass
class BodyState:
    """Joint states (``BodyFrames.joint_names`` order: rad, rad/s, N m) and the movable
    frames at sim time ``stamp_ns``."""

    stamp_ns: int
    position: list[float]
    velocity: list[float]
    effort: list[float]
    frames: list[Frame]


class BodyFrames:
    """Reads joint states and frames off a ``HopperPhysics``."""

    def __init__(self, physics: HopperPhysics):
        self.physics = physics
        body, c = physics.body, physics.cid
        self.joint_idx = [*physics.spring_idx, physics.rotor_idx]
        self.joint_names = [
            pb.getJointInfo(body, j, physicsClientId=c)[1].decode() for j in self.joint_idx
        ]
        self._k = [*physics.spring_k, 0.0]
        self._moving: list[tuple[int, int]] = []  # (parent link index, child link index)
        for j in range(pb.getNumJoints(body, physicsClientId=c)):
            info = pb.getJointInfo(body, j, physicsClientId=c)
            if info[2] != pb.JOINT_FIXED:  # parent link index (-1: the base), child == j
                self._moving.append((info[16], j))

    @property
    def frame_pairs(self) -> list[tuple[str, str]]:
        """(parent, child) of each frame ``capture`` returns, in its order."""
        names = self.physics.link_names
        return [(WORLD_FRAME, BASE_FRAME), *((names[a], names[b]) for a, b in self._moving)]

    def _relative(self, poses: dict[int, tuple], pairs) -> list[Frame]:
        names = self.physics.link_names
        out = []
        for parent, child in pairs:
            inv = pb.invertTransform(*poses[parent])
            xyz, quat = pb.multiplyTransforms(*inv, *poses[child])
            out.append(Frame(names[parent], names[child], tuple(xyz), tuple(quat)))
        return out

    def capture(self, stamp_ns: int, link_poses: list | None = None) -> BodyState:
        """The body now. Effort: the spring torque -k q - c qdot on the beam joints (what
        the physics applies), the motor's torque on the rotor. ``link_poses``: what
        ``HopperPhysics.link_poses()`` returns now, if the caller has read it already."""
        p = self.physics
        states = pb.getJointStates(p.body, self.joint_idx, physicsClientId=p.cid)
        pos = [s[0] for s in states]
        vel = [s[1] for s in states]
        effort = [-k * q - p.damping * v for k, q, v in zip(self._k, pos, vel, strict=True)]
        effort[-1] = states[-1][3]
        # world pose (position, quaternion) of each link frame by link index (-1: the foot)
        link_poses = p.link_poses() if link_poses is None else link_poses
        poses = {i - 1: (pos, quat) for i, (_, pos, quat) in enumerate(link_poses)}
        world = Frame(WORLD_FRAME, BASE_FRAME, tuple(poses[-1][0]), tuple(poses[-1][1]))
        return BodyState(stamp_ns, pos, vel, effort, [world, *self._relative(poses, self._moving)])

    def static_frames(self) -> list[Frame]:
        """The fixed joint's transform (beam tip -> motor), from the URDF's own origin (the
        link states are single precision: read back, it carries ~1e-8 m of noise)."""
        params = self.physics.params
        quat = pb.getQuaternionFromEuler((0.0, tip_joint_pitch_rad(params), 0.0))
        lengths = segment_lengths_m(params)
        return [Frame(f"seg{len(lengths)}", "motor", (lengths[-1], 0.0, 0.0), tuple(quat))]
