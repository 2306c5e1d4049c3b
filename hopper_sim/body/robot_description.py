"""Robot description: the curved beam hopper's kinematic tree, generated from
``RobotParams`` as a URDF (PyBullet loads it; the sim node publishes it).

Frames (paper Fig. 2b): x forward, y left, z up. The base link is the foot; its frame
origin lies on the ground under the beam-foot connection point J. The beam leaves J
forward and up, curves back over the foot through four pitch joints (about the segment's
local y) and four yaw joints (about the segment's local z: sideways bending), and ends at
the tip, where the supplementary segment l_o carries the motor; the rotor spins about
the motor's y axis, its mass m at radius l_r, offset to the robot's right (-y).
Joint order: P1 Y1 P2 Y2 P3 Y3 P4 Y4 (smaller index nearer the foot, as in the paper).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from hopper_sim.body.robot_params import RobotParams

FOOT_BAR_WIDTH_M = 0.02  # visual/collision section of the foot bars (mass is per length)
ROTOR_BALL_RADIUS_M = 0.008  # visual/collision size of the eccentric mass


@dataclass(frozen=True)
class SpringJoint:
    name: str
    kind: str  # "pitch" or "yaw"
    stiffness_n_m_per_rad: float
    index: int  # 1..4 within its kind


@dataclass(frozen=True)
class Box:
    center: tuple[float, float, float]
    size: tuple[float, float, float]
    mass: float


def segment_lengths_m(p: RobotParams) -> list[float]:
    """Eight segment lengths: yaw joint i joins two segments of l_yi / 2 each."""
    return [p.l_y_m[i // 2] / 2.0 for i in range(8)]


def joint_rest_pitch_rad(p: RobotParams) -> list[float]:
    """Rotation about local y of each beam joint's frame at rest (0 for the yaw joints).

    alpha_p1 is the angle between the foot (pointing back from J) and segment 1, so the
    first segment rises forward at pi - alpha_p1; each further pitch joint turns the beam
    up and back by pi - alpha_pi. A rotation about +y by a > 0 turns x towards -z, so
    upward turns are negative.
    """
    out = []
    for j in range(8):
        out.append(-(math.pi - p.alpha_p_rad[j // 2]) if j % 2 == 0 else 0.0)
    return out


def tip_joint_pitch_rad(p: RobotParams) -> float:
    """Rotation about y from the last segment's frame to the l_o segment's direction."""
    last_direction = sum(math.pi - a for a in p.alpha_p_rad)
    return last_direction - p.l_o_direction_rad


def spring_joints(p: RobotParams) -> list[SpringJoint]:
    js = []
    for j in range(8):
        i = j // 2 + 1
        if j % 2 == 0:
            js.append(SpringJoint(f"J_p{i}", "pitch", p.k_p_n_m_per_rad[i - 1], i))
        else:
            js.append(SpringJoint(f"J_y{i}", "yaw", p.k_y_n_m_per_rad[i - 1], i))
    return js


def contact_points_foot_frame(p: RobotParams) -> np.ndarray:
    """G1..G4 in the foot frame (4x3): G1, G2 forefoot (left, right), G3, G4 hindfoot."""
    xf, xh, hy = p.l_b3_m, p.l_b3_m - p.l_b2_m, p.l_b1_m / 2.0
    return np.array([[xf, hy, 0.0], [xf, -hy, 0.0], [xh, hy, 0.0], [xh, -hy, 0.0]])


def connection_point_foot_frame(p: RobotParams) -> np.ndarray:
    """J, where the beam meets the foot: the robot's position for Eqs. 8-14."""
    return np.array([0.0, 0.0, p.foot_bar_height_m])


def foot_boxes(p: RobotParams) -> list[Box]:
    h, w, rho = p.foot_bar_height_m, FOOT_BAR_WIDTH_M, p.foot_linear_density_kg_per_m
    xf, xh = p.l_b3_m, p.l_b3_m - p.l_b2_m
    return [
        Box((xf, 0.0, h / 2), (w, p.l_b1_m, h), rho * p.l_b1_m),  # forefoot
        Box((xh, 0.0, h / 2), (w, p.l_b1_m, h), rho * p.l_b1_m),  # hindfoot
        Box(((xf + xh) / 2, 0.0, h / 2), (p.l_b2_m, w, h), rho * p.l_b2_m),  # connector
    ]


def composite_inertia(boxes: list[Box]) -> tuple[float, np.ndarray, np.ndarray]:
    """Mass, centre of mass and inertia tensor about it of axis-aligned boxes."""
    m = sum(b.mass for b in boxes)
    com = sum(b.mass * np.array(b.center) for b in boxes) / m
    inertia = np.zeros((3, 3))
    for b in boxes:
        sx, sy, sz = b.size
        own = b.mass / 12.0 * np.diag([sy**2 + sz**2, sx**2 + sz**2, sx**2 + sy**2])
        r = np.array(b.center) - com
        inertia += own + b.mass * (np.dot(r, r) * np.eye(3) - np.outer(r, r))
    return m, com, inertia


# ---------------------------------------------------------------------------- URDF
def _v(xs) -> str:
    return " ".join(f"{float(x):.9g}" for x in xs)


def _inertial(mass: float, com, inertia: np.ndarray) -> str:
    i = inertia
    return (
        f'<inertial><origin xyz="{_v(com)}" rpy="0 0 0"/><mass value="{mass:.9g}"/>'
        f'<inertia ixx="{i[0, 0]:.9g}" ixy="{i[0, 1]:.9g}" ixz="{i[0, 2]:.9g}" '
        f'iyy="{i[1, 1]:.9g}" iyz="{i[1, 2]:.9g}" izz="{i[2, 2]:.9g}"/></inertial>'
    )


def _shape(tag: str, xyz, geometry: str, rpy=(0, 0, 0), material: str = "") -> str:
    mat = f'<material name="{material}"/>' if material and tag == "visual" else ""
    return (
        f'<{tag}><origin xyz="{_v(xyz)}" rpy="{_v(rpy)}"/><geometry>{geometry}</geometry>'
        f"{mat}</{tag}>"
    )


def _both(xyz, geometry: str, rpy=(0, 0, 0), material: str = "") -> str:
    return _shape("visual", xyz, geometry, rpy, material) + _shape("collision", xyz, geometry, rpy)


def urdf(p: RobotParams) -> str:
    """The URDF of the robot in its rest pose (all spring joints at 0)."""
    parts = [
        '<?xml version="1.0"?>',
        '<robot name="curved_beam_hopper">',
        '<material name="foot"><color rgba="0.35 0.35 0.4 1"/></material>',
        '<material name="beam"><color rgba="0.8 0.8 0.85 1"/></material>',
        '<material name="motor"><color rgba="0.15 0.15 0.15 1"/></material>',
        '<material name="rotor"><color rgba="0.85 0.2 0.1 1"/></material>',
        _foot_link(p),
    ]
    beam, last = _beam_links(p)
    parts += [*beam, *_motor_and_rotor(p, last), "</robot>"]
    return "\n".join(parts) + "\n"


def _foot_link(p: RobotParams) -> str:
    boxes = foot_boxes(p)
    m, com, inertia = composite_inertia(boxes)
    foot = "".join(_both(b.center, f'<box size="{_v(b.size)}"/>', material="foot") for b in boxes)
    return f'<link name="foot">{_inertial(m, com, inertia)}{foot}</link>'


def _beam_links(p: RobotParams) -> tuple[list[str], str]:
    """The eight segments and their spring joints; and the last segment's name."""
    parts = []
    lengths = segment_lengths_m(p)
    parent = "foot"
    origin = connection_point_foot_frame(p)
    for j, (sj, pitch) in enumerate(zip(spring_joints(p), joint_rest_pitch_rad(p), strict=True)):
        L = lengths[j]
        ms = p.beam_linear_density_kg_per_m * L
        seg_inertia = np.diag(
            [
                ms * (p.beam_width_m**2 + p.beam_thickness_m**2) / 12.0,
                ms * (L**2 + p.beam_thickness_m**2) / 12.0,
                ms * (L**2 + p.beam_width_m**2) / 12.0,
            ]
        )
        link = f"seg{j + 1}"
        geom = f'<box size="{_v((L, p.beam_width_m, p.beam_thickness_m))}"/>'
        parts.append(
            f'<link name="{link}">{_inertial(ms, (L / 2, 0, 0), seg_inertia)}'
            f"{_both((L / 2, 0, 0), geom, material='beam')}</link>"
        )
        axis = "0 1 0" if sj.kind == "pitch" else "0 0 1"
        parts.append(
            f'<joint name="{sj.name}" type="revolute"><parent link="{parent}"/>'
            f'<child link="{link}"/><origin xyz="{_v(origin)}" rpy="0 {pitch:.12g} 0"/>'
            f'<axis xyz="{axis}"/><limit lower="-3.14" upper="3.14" effort="1000" '
            f'velocity="1000"/><dynamics damping="0" friction="0"/></joint>'
        )
        parent, origin = link, (L, 0.0, 0.0)
    return parts, parent


def _motor_and_rotor(p: RobotParams, parent: str) -> list[str]:
    """The motor link at the beam tip (on ``parent``) and the eccentric rotor on it."""
    # Motor link: frame at the beam tip; the supplementary segment l_o (massless) leads to
    # the motor body, a cylinder along y carrying M.
    origin = (segment_lengths_m(p)[-1], 0.0, 0.0)
    r, lm, M = p.motor_radius_m, p.motor_length_m, p.motor_mass_kg
    im = np.diag([M * (3 * r**2 + lm**2) / 12, M * r**2 / 2, M * (3 * r**2 + lm**2) / 12])
    rod = f'<box size="{_v((p.l_o_m, 0.006, 0.006))}"/>'
    cyl = f'<cylinder radius="{r:.9g}" length="{lm:.9g}"/>'
    # the shaft out to the rotating object's plane (visual only: no mass, no collision)
    shaft = f'<box size="{_v((0.004, abs(p.rotor_offset_y_m), 0.004))}"/>'
    parts = [
        f'<link name="motor">{_inertial(M, (p.l_o_m, 0, 0), im)}'
        f"{_shape('visual', (p.l_o_m / 2, 0, 0), rod, material='beam')}"
        f"{_shape('visual', (p.l_o_m, p.rotor_offset_y_m / 2, 0), shaft, material='beam')}"
        f"{_both((p.l_o_m, 0, 0), cyl, rpy=(math.pi / 2, 0, 0), material='motor')}</link>",
        f'<joint name="tip" type="fixed"><parent link="{parent}"/><child link="motor"/>'
        f'<origin xyz="{_v(origin)}" rpy="0 {tip_joint_pitch_rad(p):.12g} 0"/></joint>',
    ]
    # Rotor: eccentric point-like mass m at radius l_r, spinning about the motor's y axis
    # turned about the motor's x axis (along l_o) by the shaft tilt: 0 spins the mass in the
    # plane of the beam, pi/2 across it.
    mr, rb = p.rotor_mass_kg, ROTOR_BALL_RADIUS_M
    ir = np.eye(3) * 0.4 * mr * rb**2
    ball = f'<sphere radius="{rb:.9g}"/>'
    arm = f'<box size="{_v((p.l_r_m, 0.004, 0.004))}"/>'
    parts.append(
        f'<link name="rotor">{_inertial(mr, (p.l_r_m, 0, 0), ir)}'
        f"{_shape('visual', (p.l_r_m / 2, 0, 0), arm, material='rotor')}"
        f"{_both((p.l_r_m, 0, 0), ball, material='rotor')}</link>"
    )
    parts.append(
        f'<joint name="rotor_joint" type="continuous"><parent link="motor"/>'
        f'<child link="rotor"/><origin xyz="{_v((p.l_o_m, p.rotor_offset_y_m, 0))}" '
        f'rpy="{p.rotor_shaft_tilt_rad:.12g} 0 0"/><axis xyz="0 1 0"/>'
        f'<limit effort="{p.rotor_max_torque_n_m:.9g}" '
        f'velocity="1000"/></joint>'
    )
    return parts
