"""Modes of the linearised body (foot welded): the vertical and fore-aft modes the gaits
come from, each checked against the nonlinear simulation started along it."""

from __future__ import annotations

import math

import numpy as np
import pybullet as pb
import pytest

from hopper_sim.analysis.modal_model import Analysis, analyse
from hopper_sim.body.physics import HopperPhysics, sim_physics_dt_s
from hopper_sim.body.robot_params import RobotParams, load_robot_params


# The time domain the modes are held against: the nonlinear body started along a mode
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


@pytest.fixture(scope="module")
def body():
    params = load_robot_params()
    return params, analyse(params)


def test_the_first_vertical_mode_lies_below_the_slow_band_and_moves_the_motor_up(body):
    _params, a = body
    vertical = [m for m in a.modes if m.vertical_fraction > 0.8]
    assert vertical, [round(m.omega_rad_s, 1) for m in a.modes]
    assert 15.0 < vertical[0].omega_rad_s < 30.0
    assert a.residual < 1e-10 and a.min_clearance_m > 0.0  # it stands clear of the ground
    assert list(np.round([m.omega_rad_s for m in a.modes], 6)) == sorted(
        np.round([m.omega_rad_s for m in a.modes], 6)
    )


@pytest.mark.parametrize("mode", [1, 2])  # the vertical mode and the fore-aft one
def test_a_mode_matches_the_simulation_started_along_it(body, mode):
    params, a = body
    t, q, _Q, _X = free_vibration(params, a, mode, duration_s=2.0)
    w = spectral_peak(t, q)
    m = a.modes[mode]
    damped = m.omega_rad_s * np.sqrt(max(0.0, 1 - m.damping_ratio**2))
    assert w == pytest.approx(damped, rel=0.01)
