"""The modal model's Jacobians checked (``analysis.modal_model``): pybullet's
calculateJacobian against finite differences of the links' positions."""

from __future__ import annotations

import numpy as np

from hopper_sim.analysis.modal_model import analyse
from hopper_sim.body.physics import HopperPhysics, sim_physics_dt_s
from hopper_sim.body.robot_params import RobotParams
from hopper_sim.common.lazy_pybullet import pb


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
