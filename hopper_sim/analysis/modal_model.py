"""Modal analysis of the linearised curved-beam hopper body, foot welded to the world.

The body is built exactly as the simulator builds it
(``HopperPhysics(params, dt, fixed_foot=True)``); ``hopper-modal`` (``analysis.modal``)
prints its eight modes (see docs/calibration.md for what they show).

Model
-----
Movable joints of the fixed-base body: 8 spring joints (P1 Y1 .. P4 Y4) and the rotor.
With the rotor locked at angle ``rotor_angle`` the 8 spring angles q obey

    M(q) qdd + c qd + k q + G(q) + (velocity terms) = 0,

G(q) = pb.calculateInverseDynamics(q, 0, 0) on the spring joints (gravity torques).
Static equilibrium q0: k q0 + G(q0) = 0 (scipy fsolve from 0).
Linearised about q0: M0 dq'' + c dq' + K dq = 0 with M0 = spring block of
pb.calculateMassMatrix(q0), K = diag(k) + dG/dq (central finite differences).
Undamped modes: K v = w^2 M0 v (scipy.linalg.eigh, v mass-normalised).
Damping with C = c I: modal estimate zeta_i = c v_i^T v_i / (2 w_i) (v_i mass-normalised);
the exact value (C is not proportional, so modes couple slightly) comes from the
eigenvalues of the 16x16 first-order system and is reported alongside.

Tip: "tip" is the motor link. Two points of it are mapped with pb.calculateJacobian:
the motor's centre of mass (the link COM, l_o beyond the beam tip; this is the point
used for ``tip_direction_xyz``/``vertical_fraction``) and the beam tip itself (the motor
link's frame origin, where l_o starts). Note: in pybullet 3.2.7 calculateJacobian's
localPosition is measured from the URDF link frame, not from the link's centre of mass as
its docstring says (``analysis.modal_check.check_jacobian`` verifies the Jacobians used here).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
import scipy.linalg
from scipy.optimize import fsolve

from hopper_sim.body.physics import HopperPhysics, sim_physics_dt_s
from hopper_sim.body.robot_description import ROTOR_BALL_RADIUS_M
from hopper_sim.body.robot_params import RobotParams
from hopper_sim.common.lazy_pybullet import pb

JOINT_NAMES = ["P1", "Y1", "P2", "Y2", "P3", "Y3", "P4", "Y4"]


class Mode(NamedTuple):
    omega_rad_s: float
    damping_ratio: float  # modal estimate, C = c I projected on the undamped mode
    joint_shape: np.ndarray  # 8 spring angles, max |component| = 1, largest positive
    tip_direction_xyz: np.ndarray  # unit vector of the motor-COM displacement
    vertical_fraction: float  # (dz)^2 / |d|^2 of the motor-COM displacement


@dataclass
class Analysis:
    params: RobotParams
    rotor_angle: float
    q0: np.ndarray  # equilibrium spring angles (rad)
    residual: float  # max |k q0 + G(q0)| (N m)
    M: np.ndarray  # 8x8
    K: np.ndarray  # 8x8 (symmetrised)
    K_asym: float  # max |K - K^T| before symmetrising (N m/rad)
    omegas: np.ndarray  # 8, rad/s
    V: np.ndarray  # 8x8 mass-normalised mode shapes (columns)
    zeta_modal: np.ndarray
    zeta_exact: np.ndarray  # from the damped first-order eigenproblem, matched to modes
    omega_damped: np.ndarray  # |imag| of the damped eigenvalues, matched to modes
    J_motor: np.ndarray  # 3x8 linear Jacobian of the motor COM (spring columns)
    J_btip: np.ndarray  # 3x8 linear Jacobian of the beam tip (motor-link frame origin)
    J_rotor: np.ndarray  # 3x8 linear Jacobian of the rotating mass
    motor_pos: np.ndarray  # world positions at q0
    btip_pos: np.ndarray
    rotor_axis_pos: np.ndarray
    min_clearance_m: float  # lowest point of motor cylinder / rotor-ball circle above z=0
    modes: list[Mode]


def _movable(body: int, cid: int) -> list[int]:
    n = pb.getNumJoints(body, physicsClientId=cid)
    return [
        j for j in range(n) if pb.getJointInfo(body, j, physicsClientId=cid)[2] != pb.JOINT_FIXED
    ]


def _full_q(q8, rotor_angle, movable, spring_idx, rotor_idx) -> list[float]:
    q = [0.0] * len(movable)
    for qi, j in zip(q8, spring_idx, strict=True):
        q[movable.index(j)] = float(qi)
    q[movable.index(rotor_idx)] = float(rotor_angle)
    return q


def _normalise_shape(v: np.ndarray) -> np.ndarray:
    s = v / np.max(np.abs(v))
    i = int(np.argmax(np.abs(s)))
    return s if s[i] > 0 else -s


class _Linearised:
    """The welded body's spring joints, rotor locked: gravity torques and equilibrium."""

    def __init__(self, sim: HopperPhysics, rotor_angle: float):
        self.sim, self.rotor_angle = sim, rotor_angle
        self.movable = _movable(sim.body, sim.cid)
        self.sidx = [self.movable.index(j) for j in sim.spring_idx]
        self.k = np.array(sim.spring_k)
        self.zeros = [0.0] * len(self.movable)

    def qfull(self, q8) -> list[float]:
        s = self.sim
        return _full_q(q8, self.rotor_angle, self.movable, s.spring_idx, s.rotor_idx)

    def grav(self, q8) -> np.ndarray:
        z = self.zeros
        tau = pb.calculateInverseDynamics(
            self.sim.body, self.qfull(q8), z, z, physicsClientId=self.sim.cid
        )
        return np.array(tau)[self.sidx]

    def equilibrium(self) -> tuple[np.ndarray, float]:
        """q0 with k q0 + G(q0) = 0 (rad) and the residual (N m)."""

        def resid(q8):
            return self.k * q8 + self.grav(q8)

        q0, _info, ier, msg = fsolve(resid, np.zeros(8), full_output=True, xtol=1e-13)
        res = float(np.max(np.abs(resid(q0))))
        if ier != 1 or res > 1e-8:
            raise RuntimeError(f"static equilibrium not found: {msg} (residual {res:g})")
        return q0, res

    def stiffness(self, q0, fd_step: float) -> tuple[np.ndarray, float]:
        """diag(k) + dG/dq (symmetrised, N m/rad) and its asymmetry before."""
        dG = np.zeros((8, 8))
        for j in range(8):
            e = np.zeros(8)
            e[j] = fd_step
            dG[:, j] = (self.grav(q0 + e) - self.grav(q0 - e)) / (2 * fd_step)
        K_raw = np.diag(self.k) + dG
        return 0.5 * (K_raw + K_raw.T), float(np.max(np.abs(K_raw - K_raw.T)))

    def mass(self, q0) -> np.ndarray:
        Mfull = np.array(
            pb.calculateMassMatrix(self.sim.body, self.qfull(q0), physicsClientId=self.sim.cid)
        )
        M = Mfull[np.ix_(self.sidx, self.sidx)]
        return 0.5 * (M + M.T)

    def jacobian(self, link: int, local, q0) -> np.ndarray:
        z = self.zeros
        lin, _ = pb.calculateJacobian(
            self.sim.body, link, local, self.qfull(q0), z, z, physicsClientId=self.sim.cid
        )
        return np.array(lin)[:, self.sidx]


def _exact_damping(M, K, c, V) -> tuple[np.ndarray, np.ndarray]:
    """Damping ratios and damped frequencies of M x'' + c x' + K x = 0, matched to the
    undamped modes V by mass-weighted overlap (nan: overdamped)."""
    from scipy.optimize import linear_sum_assignment

    Minv = np.linalg.inv(M)
    A = np.block([[np.zeros((8, 8)), np.eye(8)], [-Minv @ K, -c * Minv]])
    lam, Y = np.linalg.eig(A)
    osc = lam.imag > 1e-9
    lam_c, Y_c = lam[osc], Y[:8, osc]
    zeta_exact = np.full(8, np.nan)
    omega_d = np.full(8, np.nan)
    if len(lam_c):
        # mass-weighted overlap |v_i^T M y_j| / sqrt(y_j^H M y_j) (v_i mass-normalised)
        ov = np.abs(V.T @ M @ Y_c) / np.sqrt(np.abs(np.einsum("ij,ik,kj->j", Y_c.conj(), M, Y_c)))
        rows, cols = linear_sum_assignment(-ov)
        for i, j in zip(rows, cols, strict=True):
            if ov[i, j] > 0.5:
                zeta_exact[i] = -lam_c[j].real / abs(lam_c[j])
                omega_d[i] = lam_c[j].imag
    return zeta_exact, omega_d


def _modes(V, omegas, zeta_modal, J_motor) -> list[Mode]:
    out = []
    for i in range(8):
        shape = _normalise_shape(V[:, i])
        d = J_motor @ shape
        n = float(np.linalg.norm(d))
        vertical = float(d[2] ** 2 / n**2) if n > 0 else 0.0
        out.append(
            Mode(float(omegas[i]), float(zeta_modal[i]), shape, d / n if n > 0 else d, vertical)
        )
    return out


def analyse(params: RobotParams, rotor_angle: float = 0.0, fd_step: float = 1e-6) -> Analysis:
    """The modes of ``params``'s body, foot welded, rotor locked at ``rotor_angle`` (rad);
    ``fd_step`` (rad) for the gravity stiffness."""
    sim = HopperPhysics(params, sim_physics_dt_s(), fixed_foot=True)
    try:
        lin = _Linearised(sim, rotor_angle)
        q0, res = lin.equilibrium()
        K, K_asym = lin.stiffness(q0, fd_step)
        M = lin.mass(q0)
        w2, V = scipy.linalg.eigh(K, M)
        if np.any(w2 <= 0):
            raise RuntimeError(f"linearised body is not stable at q0: w^2 = {w2}")
        omegas = np.sqrt(w2)
        c = params.joint_damping_n_m_s_per_rad
        zeta_modal = c * np.sum(V * V, axis=0) / (2 * omegas)
        zeta_exact, omega_d = _exact_damping(M, K, c, V)
        at_q0 = _posed(sim, lin, params, q0)
        modes_out = _modes(V, omegas, zeta_modal, at_q0["J_motor"])
        return Analysis(
            params,
            rotor_angle,
            q0,
            res,
            M,
            K,
            K_asym,
            omegas,
            V,
            zeta_modal,
            zeta_exact,
            omega_d,
            modes=modes_out,
            **at_q0,
        )
    finally:
        sim.close()


def _posed(sim: HopperPhysics, lin: _Linearised, params: RobotParams, q0) -> dict:
    """The body posed at ``q0``: the Jacobians of the motor COM, the beam tip and the
    rotor mass, their positions and the smallest ground clearance (Analysis fields)."""
    body, cid = sim.body, sim.cid
    # Jacobians at q0 (forward kinematics first: calculateJacobian uses the link state)
    for qi, j in zip(lin.qfull(q0), lin.movable, strict=True):
        pb.resetJointState(body, j, qi, 0.0, physicsClientId=cid)
    tip, rotor_link = sim.tip_link, sim.rotor_idx  # the rotor link's index = its joint's
    # localPosition: pybullet's docstring says "around its center of mass", but in this
    # build it is measured from the URDF link frame (checked against finite differences
    # of getLinkState positions for links 0, 3, 7, 8 and the rotor: check_jacobian()).
    # Motor COM at (l_o, 0, 0) of the motor link; the beam tip is its frame origin.
    jacobians = {
        "J_motor": lin.jacobian(tip, [params.l_o_m, 0.0, 0.0], q0),
        "J_btip": lin.jacobian(tip, [0.0, 0.0, 0.0], q0),
        "J_rotor": lin.jacobian(rotor_link, [params.l_r_m, 0.0, 0.0], q0),
    }
    st = pb.getLinkState(body, tip, computeForwardKinematics=1, physicsClientId=cid)
    motor_pos, btip_pos = np.array(st[0]), np.array(st[4])
    rst = pb.getLinkState(body, rotor_link, computeForwardKinematics=1, physicsClientId=cid)
    rotor_axis = np.array(rst[4])
    clearance = min(
        motor_pos[2] - params.motor_radius_m,
        rotor_axis[2] - params.l_r_m - ROTOR_BALL_RADIUS_M,  # over a full turn
    )
    return jacobians | {
        "motor_pos": motor_pos,
        "btip_pos": btip_pos,
        "rotor_axis_pos": rotor_axis,
        "min_clearance_m": float(clearance),
    }
