"""Modal analysis of the linearised curved-beam hopper body, foot welded to the world.

The body is built exactly as the simulator builds it
(``HopperPhysics(params, dt, fixed_foot=True)``). ``hopper-modal [--model robot.yaml]``
prints the eight modes (see docs/calibration.md for what they show).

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
its docstring says (check_jacobian() verifies the Jacobians used here).
"""

from __future__ import annotations

import math
import sys
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
import scipy.linalg
from scipy.optimize import fsolve

from hopper_sim.body.physics import HopperPhysics, sim_physics_dt_s
from hopper_sim.body.robot_description import ROTOR_BALL_RADIUS_M
from hopper_sim.body.robot_params import RobotParams, load_robot_params
from hopper_sim.common.cli import OneLineParser
from hopper_sim.common.contract import ExitCode
from hopper_sim.common.lazy_pybullet import pb
from hopper_sim.common.param_spec import ParameterError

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


# ---------------------------------------------------------------------------- helpers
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


# ---------------------------------------------------------------------------- analysis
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


def check_jacobian(
    params: RobotParams, rotor_angle: float = 0.0, h: float = 1e-4
) -> dict[str, float]:
    """Max |J_pybullet - J_finite-difference| (m/rad) for the motor COM, beam tip and rotor
    mass at q0 (finite differences of getLinkState positions, which are single precision:
    expect ~1e-4 at h = 1e-4)."""
    a = analyse(params, rotor_angle)
    sim = HopperPhysics(params, sim_physics_dt_s(), fixed_foot=True)
    try:
        b, c = sim.body, sim.cid
        pb.resetJointState(b, sim.rotor_idx, rotor_angle, 0.0, physicsClientId=c)

        def points(q8):
            for qi, j in zip(q8, sim.spring_idx, strict=True):
                pb.resetJointState(b, j, float(qi), 0.0, physicsClientId=c)
            out = []
            for link, local in [
                (sim.tip_link, (params.l_o_m, 0, 0)),
                (sim.tip_link, (0, 0, 0)),
                (sim.rotor_idx, (params.l_r_m, 0, 0)),
            ]:
                st = pb.getLinkState(b, link, computeForwardKinematics=1, physicsClientId=c)
                R = np.array(pb.getMatrixFromQuaternion(st[5])).reshape(3, 3)
                out.append(np.array(st[4]) + R @ np.array(local, dtype=float))
            return out

        J = [np.zeros((3, 8)) for _ in range(3)]
        for j in range(8):
            e = np.zeros(8)
            e[j] = h
            plus, minus = points(a.q0 + e), points(a.q0 - e)
            for k in range(3):
                J[k][:, j] = (plus[k] - minus[k]) / (2 * h)
        return {
            name: float(np.max(np.abs(Jfd - Jpb)))
            for name, Jfd, Jpb in zip(
                ["motor_com", "beam_tip", "rotor_mass"],
                J,
                [a.J_motor, a.J_btip, a.J_rotor],
                strict=True,
            )
        }
    finally:
        sim.close()


# ---------------------------------------------------------------------------- time domain
def free_vibration(
    params: RobotParams,
    a: Analysis,
    mode_index: int,
    amp_rad: float = 0.01,
    duration_s: float = 2.0,
    joint: int | None = None,
):
    """Foot-welded HopperPhysics run from q0 + amp * shape (rotor held at 0 rad/s by its
    velocity motor); returns (t, q(t) of ``joint``, all joint angles, motor-COM positions)."""
    shape = a.modes[mode_index].joint_shape
    joint = int(np.argmax(np.abs(shape))) if joint is None else joint
    sim = HopperPhysics(params, sim_physics_dt_s(), fixed_foot=True)
    try:
        q_init = a.q0 + amp_rad * shape
        for qi, j in zip(q_init, sim.spring_idx, strict=True):
            pb.resetJointState(sim.body, j, float(qi), 0.0, physicsClientId=sim.cid)
        pb.resetJointState(sim.body, sim.rotor_idx, a.rotor_angle, 0.0, physicsClientId=sim.cid)
        n = round(duration_s / sim.dt)
        Q = np.empty((n, 8))
        X = np.empty((n, 3))  # motor centre of mass, world
        for i in range(n):
            sim.step(1)
            Q[i] = sim.joint_positions()
            X[i] = pb.getLinkState(
                sim.body, sim.tip_link, computeForwardKinematics=1, physicsClientId=sim.cid
            )[0]
        t = (np.arange(n) + 1) * sim.dt
        return t, Q[:, joint], Q, X
    finally:
        sim.close()


def spectral_peak(t: np.ndarray, x: np.ndarray, pad: int = 64) -> float:
    """Peak of the zero-padded, Hann-windowed FFT (rad/s), parabolic interpolation."""
    x = x - x.mean()
    n = len(x)
    X = np.abs(np.fft.rfft(x * np.hanning(n), n * pad))
    f = np.fft.rfftfreq(n * pad, t[1] - t[0])
    i = int(np.argmax(X[1:])) + 1
    if i + 1 >= len(X):
        return float("nan")
    y0, y1, y2 = np.log(X[i - 1 : i + 2])
    delta = 0.5 * (y0 - y2) / (y0 - 2 * y1 + y2)
    return 2 * math.pi * (f[i] + delta * (f[1] - f[0]))


# ---------------------------------------------------------------------------- report
def table(a: Analysis) -> str:
    hdr = (
        f"rotor angle {a.rotor_angle:.4f} rad | motor {a.params.motor_mass_kg * 1e3:.1f} g | "
        f"eq. residual {a.residual:.1e} N m | K asym {a.K_asym:.1e} N m/rad | "
        f"clearance {a.min_clearance_m * 1e3:.1f} mm\n"
        f"q0 (rad): "
        + " ".join(f"{n}={q:+.4f}" for n, q in zip(JOINT_NAMES, a.q0, strict=True))
        + "\n"
    )
    lines = [
        (
            "| # | w (rad/s) | f (Hz) | zeta modal | zeta exact "
            "| joint shape P1 Y1 P2 Y2 P3 Y3 P4 Y4 | motor-COM dir (x,y,z) "
            "| vert frac motor | vert frac beam tip | norm d motor (m/rad) |"
        ),
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for i, m in enumerate(a.modes):
        dbt = a.J_btip @ m.joint_shape
        dm = a.J_motor @ m.joint_shape
        lines.append(
            f"| {i + 1} | {m.omega_rad_s:.2f} | {m.omega_rad_s / (2 * math.pi):.2f} | "
            f"{m.damping_ratio:.4f} | {a.zeta_exact[i]:.4f} | "
            + " ".join(f"{s:+.2f}" for s in m.joint_shape)
            + " | ("
            + ", ".join(f"{c:+.2f}" for c in m.tip_direction_xyz)
            + f") | {m.vertical_fraction:.3f} | {dbt[2] ** 2 / (dbt @ dbt):.3f}"
            + f" | {np.linalg.norm(dm):.3f} |"
        )
    return hdr + "\n".join(lines)


def main(argv=None) -> int:

    ap = OneLineParser(
        prog="hopper-modal", description="Modes of the linearised body, foot welded."
    )
    ap.add_argument("--model", default=None, help="robot YAML (default config/robot.yaml)")
    args = ap.parse_args(argv)
    try:
        p = load_robot_params(args.model)
    except ParameterError as e:
        print(f"hopper-modal: {e}", file=sys.stderr)
        return ExitCode.USAGE
    print(
        "Jacobian check (max |pybullet - finite difference|, m/rad):",
        {k: f"{v:.1e}" for k, v in check_jacobian(p).items()},
    )
    for ra in (0.0, math.pi / 2):
        print(f"\n### rotor angle {ra:.4f} rad")
        print(table(analyse(p, ra)))
    return ExitCode.OK


if __name__ == "__main__":
    sys.exit(main())
