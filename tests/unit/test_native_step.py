"""The native physics step (a PyBullet plugin) against the Python reference step: the same
trajectory bit for bit, on the ground, walking, and into an instability."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pybullet as pb
import pytest

from hopper_sim.body import native_step
from hopper_sim.body.contact import GroundContact
from hopper_sim.body.native_step import NativeStep, NativeStepUnavailable, PhysicsStep
from hopper_sim.body.physics import HopperPhysics
from hopper_sim.body.robot_params import load_robot_params
from hopper_sim.body.simulator import HopperSimulator
from hopper_sim.common.param_spec import ParameterError
from hopper_sim.nodes.sim_params import sim_config

DT = 1.0 / 2000.0
UNSTABLE_BODY = Path(__file__).resolve().parents[1] / "data" / "unstable_robot.yaml"


def full_state(sim: HopperPhysics) -> np.ndarray:
    """Base pose and velocity, every joint's position and velocity, the tip's state."""
    c = sim.cid
    pos, orn = pb.getBasePositionAndOrientation(sim.body, physicsClientId=c)
    lin, ang = pb.getBaseVelocity(sim.body, physicsClientId=c)
    joints = pb.getJointStates(sim.body, range(pb.getNumJoints(sim.body, physicsClientId=c)), c)
    tip_p, tip_v = sim.tip_state()
    return np.array(
        [*pos, *orn, *lin, *ang, *(s[0] for s in joints), *(s[1] for s in joints), *tip_p, *tip_v]
    )


def both(params, **kw) -> dict[PhysicsStep, HopperPhysics]:
    return {k: HopperPhysics(params, DT, physics_step=k, **kw) for k in PhysicsStep}


def test_native_step_is_the_python_step_bit_for_bit():
    """Settle, then walk at both attractors: every state variable equal, not close."""
    sims = both(load_robot_params(), rotor_start_angle_rad=1.0)
    try:
        for sim in sims.values():
            assert sim.settle(0.5, 0.2)
        states = {k: full_state(s) for k, s in sims.items()}
        assert np.array_equal(*states.values())
        for omega, seconds in ((42.5, 1.5), (27.5, 1.0)):
            for sim in sims.values():
                sim.set_rotor_omega(omega)
                assert sim.step(round(seconds / DT))
            a, b = (full_state(s) for s in sims.values())
            assert np.array_equal(a, b), f"{omega} rad/s: max difference {np.abs(a - b).max()}"
        native = sims[PhysicsStep.NATIVE]
        assert native.native.steps_applied() == native.step_count  # forces at every step
        moved = full_state(native)[:2] - states[PhysicsStep.NATIVE][:2]
        assert np.hypot(*moved) > 1e-3  # the robot walked: the contact forces were applied
    finally:
        for sim in sims.values():
            sim.close()


def test_native_step_does_not_use_the_python_contact(monkeypatch):
    def refuse(*_):
        raise AssertionError("the Python contact ran")

    monkeypatch.setattr(GroundContact, "force", refuse)
    sim = HopperPhysics(load_robot_params(), DT, physics_step=PhysicsStep.NATIVE)
    try:
        assert sim.step(2000)  # 1 s on the ground: it stands, held up by the plugin's contact
        assert sim.base_pose()[0][2] > 0.0
    finally:
        sim.close()


def test_native_step_strikes_the_ground_as_the_python_step_does():
    """A body that is unstable at 10 rad/s: the same step, the same link."""
    from hopper_sim.body.robot_params import load_robot_params as load

    sims = both(load(UNSTABLE_BODY))
    try:
        ends = {}
        for k, sim in sims.items():
            assert sim.settle(1.0, 0.5)
            sim.set_rotor_omega(10.0)
            assert not sim.step(round(20.0 / DT))
            ends[k] = (sim.step_count, sim.instability.link)
        assert ends[PhysicsStep.NATIVE] == ends[PhysicsStep.PYTHON]
    finally:
        for sim in sims.values():
            sim.close()


def test_simulator_takes_the_step_from_its_parameters():
    cfg = sim_config(duration_s=0.1, gravity_ramp_s=0.1, settle_s=0.1, physics_step="python")
    sim = HopperSimulator(load_robot_params(), cfg)
    try:
        assert sim.physics.native is None
    finally:
        sim.close()
    with pytest.raises(ParameterError, match="physics_step"):
        sim_config(physics_step="fortran")


def test_missing_library_is_one_clear_error(monkeypatch, tmp_path):
    monkeypatch.setattr(native_step, "library_path", lambda: tmp_path / "absent.so")
    with pytest.raises(NativeStepUnavailable, match="make setup"):
        HopperPhysics(load_robot_params(), DT, physics_step=PhysicsStep.NATIVE)


def test_malformed_configuration_is_refused():
    cid = pb.connect(pb.DIRECT)
    try:
        body = pb.createMultiBody(1.0, pb.createCollisionShape(pb.GEOM_SPHERE, radius=0.1,
                                                                physicsClientId=cid),
                                  physicsClientId=cid)  # fmt: skip
        with pytest.raises(RuntimeError, match="refused"):
            NativeStep(cid, body, [(7, 6)], [1.0, 2.0], 0.1, (1.0,) * 6, [(0.0,) * 3] * 4)
    finally:
        pb.disconnect(cid)
