"""Physics core (no ROS): weight on the contacts, drift at rest, the springs, determinism."""

from __future__ import annotations

import numpy as np
import pybullet as pb
import pytest

from hopper_sim.body.contact import GroundContact
from hopper_sim.body.physics import GRAVITY_M_S2, HopperPhysics
from hopper_sim.body.robot_params import load_robot_params
from hopper_sim.body.simulator import HopperSimulator, goal_bearing_rad
from hopper_sim.nodes.sim_params import sim_config

DT = 1.0 / 2000.0


@pytest.fixture(scope="module")
def params():
    return load_robot_params()


def test_contact_model_equations(params):
    c = GroundContact(params.ground, 1)
    assert c.force(0, 0.1, 0.2, 0.001, 1.0, 1.0, -1.0) == (0.0, 0.0, 0.0)  # airborne: Eq. 5
    fx, fy, fz = c.force(0, 0.1, 0.2, -1e-4, 0.0, 0.0, 0.0)  # touchdown at (0.1, 0.2)
    assert (fx, fy) == (0.0, 0.0) and fz == pytest.approx(1e5 * 1e-4)  # Eq. 6
    fx, fy, fz = c.force(0, 0.13, 0.18, -1e-4, 0.5, -0.5, 2.0)
    assert fx == pytest.approx(-10 * 0.03 - 10 * 0.5)  # Eq. 2, anchored spring + damper
    assert fy == pytest.approx(-10 * -0.02 - 10 * -0.5)  # Eq. 3
    assert fz == pytest.approx(max(0.0, 10.0 - 20.0))  # Eq. 7: never pulls
    c.force(0, 0.5, 0.5, 0.01, 0, 0, 0)  # lift off, then a new touchdown re-anchors
    fx, fy, _ = c.force(0, 0.6, 0.6, -1e-5, 0.0, 0.0, 0.0)
    assert (fx, fy) == (0.0, 0.0)


def test_at_rest_contacts_carry_the_weight_and_foot_stays(params):
    sim = HopperPhysics(params, DT)
    try:
        assert sim.step(int(2.0 / DT))  # settle
        j0, _ = sim.connection_point()
        forces = []
        for _ in range(int(10.0 / DT) // 20):
            assert sim.step(20)
            forces.append(sum(sim.contact_normal_forces()))
        j1, _ = sim.connection_point()
        weight = sim.total_mass_kg() * GRAVITY_M_S2
        assert np.mean(forces[-200:]) == pytest.approx(weight, rel=0.02)
        assert np.hypot(*(j1 - j0)[:2]) < 1e-3
    finally:
        sim.close()


def test_spring_static_deflection_matches_torque_over_k(params):
    """Foot welded: at rest each joint's spring torque -k q balances gravity's torque
    on it (inverse dynamics at zero velocity), i.e. q = tau / k."""
    sim = HopperPhysics(params.replace(joint_damping_n_m_s_per_rad=0.05), DT, fixed_foot=True)
    try:
        assert sim.step(int(15.0 / DT))
        q = sim.joint_positions()
        n = pb.getNumJoints(sim.body, physicsClientId=sim.cid)
        movable = [
            j
            for j in range(n)
            if pb.getJointInfo(sim.body, j, physicsClientId=sim.cid)[2] != pb.JOINT_FIXED
        ]
        qs = [pb.getJointState(sim.body, j, physicsClientId=sim.cid)[0] for j in movable]
        tau_g = pb.calculateInverseDynamics(
            sim.body, qs, [0.0] * len(qs), [0.0] * len(qs), physicsClientId=sim.cid
        )
        for i, (k, qi) in enumerate(zip(sim.spring_k, q, strict=True)):
            expected = tau_g[movable.index(sim.spring_idx[i])] / k
            if abs(expected) > 1e-3:  # the pitch joints carry the weight
                assert -qi == pytest.approx(expected, rel=0.05), sim.springs[i].name
    finally:
        sim.close()


def test_same_parameters_same_trajectory(params):
    def run():
        s = HopperSimulator(params, sim_config(physics_dt_s=DT, duration_s=2.0, settle_s=0.5))
        out = []
        for k in range(40):
            out += [t.position.copy() for t in s.advance(30.0 + (k % 7))]
        s.close()
        return np.array(out)

    assert np.array_equal(run(), run())


def test_control_period_must_be_whole_multiple(params):
    from hopper_sim.common.param_spec import ParameterError

    with pytest.raises(ParameterError, match="control_dt_s"):
        HopperSimulator(params, sim_config(physics_dt_s=0.0003, control_dt_s=0.05))


def test_contact_wrench_equals_the_four_point_forces(params):
    """One step applying the contacts as a wrench at the centre of mass gives the same
    state as applying each contact force at its point (the straightforward reading).
    On the Python step, whose state this test steps by hand (the native step is the same
    bit for bit: test_native_step.py)."""
    import copy

    from hopper_sim.body.native_step import PhysicsStep

    sim = HopperPhysics(params, DT, physics_step=PhysicsStep.PYTHON)
    try:
        sim.set_rotor_omega(42.5)
        assert sim.step(3000)
        saved = pb.saveState(physicsClientId=sim.cid)
        contact_state = copy.deepcopy(sim.contact.__dict__)

        def state():
            pos, orn = pb.getBasePositionAndOrientation(sim.body, physicsClientId=sim.cid)
            lin, ang = pb.getBaseVelocity(sim.body, physicsClientId=sim.cid)
            return np.array(pos + orn + lin + ang + tuple(sim.joint_positions()))

        sim.step(1)
        wrench = state()
        pb.restoreState(saved, physicsClientId=sim.cid)
        sim.contact.__dict__.update(copy.deepcopy(contact_state))
        c = sim.cid
        (px, py, pz), orn = pb.getBasePositionAndOrientation(sim.body, physicsClientId=c)
        lin, ang = pb.getBaseVelocity(sim.body, physicsClientId=c)
        rot = np.array(pb.getMatrixFromQuaternion(orn)).reshape(3, 3)
        for i, g in enumerate(sim.g_rel):
            r = rot @ np.array(g)
            v = np.array(lin) + np.cross(ang, r)
            f = sim.contact.force(i, px + r[0], py + r[1], pz + r[2], *v)
            pb.applyExternalForce(
                sim.body,
                -1,
                f,
                tuple(np.array((px, py, pz)) + r),
                pb.WORLD_FRAME,
                physicsClientId=c,
            )
        states = pb.getJointStates(sim.body, sim.spring_idx, physicsClientId=c)
        taus = [-k * s[0] - sim.damping * s[1] for k, s in zip(sim.spring_k, states, strict=True)]
        pb.setJointMotorControlArray(
            sim.body, sim.spring_idx, pb.TORQUE_CONTROL, forces=taus, physicsClientId=c
        )
        pb.stepSimulation(physicsClientId=c)
        assert any(contact_state["in_contact"])
        assert np.allclose(state(), wrench, rtol=0, atol=1e-12)
    finally:
        sim.close()


def test_body_markers_follow_the_body_and_reuse_one_message(params):
    """The marker array is updated in place: each update must show the pose of now."""
    from builtin_interfaces.msg import Time

    from hopper_sim.nodes.body_markers import BodyMarkers

    sim = HopperSimulator(params, sim_config(settle_s=0.2))
    try:
        markers = BodyMarkers(params, sim.physics)
        first = markers.update(Time(sec=1))
        beam_before = [(p.x, p.y, p.z) for p in first.markers[1].points]
        tip, _vel = sim.physics.tip_state()
        assert np.allclose(beam_before[-2], tip)  # strip: 8 segments, tip, motor body
        g = [(p.x, p.y, p.z) for p in first.markers[0].points[:4]]
        assert all(abs(z) < 1e-3 for _x, _y, z in g)  # G1..G4 on the ground
        for _ in range(10):
            sim.advance(45.0)
        again = markers.update(Time(sec=2))
        assert again.markers[1].header.stamp.sec == 2
        beam_after = [(p.x, p.y, p.z) for p in again.markers[1].points]
        assert not np.allclose(beam_before, beam_after)
        assert np.allclose(beam_after[-2], sim.physics.tip_state()[0])
        # what the simulator publishes: the same array as CDR bytes from its template
        from rclpy.serialization import deserialize_message, serialize_message
        from visualization_msgs.msg import MarkerArray

        from hopper_sim.wire.cdr_canonical import canonical

        for _ in range(3):
            sim.advance(45.0)
            ns = 123_456_789_012
            data = markers.encode(ns)
            msg = markers.update(Time(sec=123, nanosec=456_789_012))
            assert data == canonical(serialize_message(msg), MarkerArray)
            back = deserialize_message(data, MarkerArray)
            assert [(p.x, p.y, p.z) for p in back.markers[1].points] == [
                (p.x, p.y, p.z) for p in msg.markers[1].points
            ]
    finally:
        sim.close()


def test_markers_and_body_states_show_the_body_at_their_own_stamp(params):
    """A tip sample's markers are drawn from the links as they were at its stamp, not as
    they are when the period's samples are published (its end): the strip's tip point is
    the sample's tip position, and the foot bars sit where the sample's world -> foot
    frame puts the foot; a sample's body state and markers are read at one instant."""
    from hopper_sim.nodes.body_markers import BodyMarkers

    sim = HopperSimulator(params, sim_config(settle_s=0.2))
    try:
        markers = BodyMarkers(params, sim.physics)
        for _ in range(3):  # the third period holds samples 11-15: a marker at the 12th
            samples = sim.advance(45.0)
        drawn = [s for s in samples if s.poses is not None]
        assert drawn and len(drawn) < len(samples)  # 25 of 100 Hz: every 4th sample
        end_tip = sim.physics.tip_state()[0]
        for s in drawn:
            beam, foot = markers._coords(s.poses)[1], s.poses[0]
            assert np.allclose(beam[-2], s.position, atol=1e-6)  # the strip: ..., tip, motor
            if s is not samples[-1]:  # the body moved between the sample and the end
                assert not np.allclose(beam[-2], end_tip, atol=1e-4)
            if s.body is not None:  # 50 Hz body states: every marker sample has one
                world = s.body.frames[0]
                assert np.allclose(world.xyz, foot[1]) and np.allclose(world.quat, foot[2])
        assert all(s.body is not None for s in drawn)
    finally:
        sim.close()


def test_quasi_static_settle_meets_the_static_solve_without_overshoot(params):
    """Gravity ramped 0 -> g: the pitch joints end within 3 % of the static equilibrium
    (foot welded, solved from the spring and gravity torques) and never stray from it by
    more than 8 %, both as a share of the largest static sag (a joint near balance, such
    as P1 of the default body at 0.0002 rad, has no meaningful share of its own; measured
    on the default body: 0.05 % at the end, 0.8 % at worst); released under full gravity
    at once, the same body strays by over 40 % (measured: 99 %)."""
    from hopper_sim.analysis.modal_model import analyse

    q_static = np.array(analyse(params).q0)
    pitch = [i for i, s in enumerate(spring_joints_of(params)) if s.kind == "pitch"]
    sag = float(np.max(np.abs(q_static[pitch])))

    def worst_stray(sim, n_chunks, chunk_steps):
        worst = 0.0
        for _ in range(n_chunks):
            assert sim.step(chunk_steps)
            q = np.array(sim.joint_positions())[pitch]
            worst = max(worst, float(np.max(np.abs(q - q_static[pitch]))) / sag)
        return worst, q

    sim = HopperPhysics(params, DT)
    try:
        assert sim.settle(4.0, 0.0)
        stray, q = worst_stray(sim, 20, 100)  # 1 s more at full g
        assert np.max(np.abs(q - q_static[pitch])) < 0.03 * sag
        assert stray < 0.08
    finally:
        sim.close()
    sim = HopperPhysics(params, DT)  # no ramp: full gravity at once
    try:
        stray, _q = worst_stray(sim, 100, 10)
        assert stray > 0.4
    finally:
        sim.close()


def spring_joints_of(params):
    from hopper_sim.body.robot_description import spring_joints

    return spring_joints(params)


@pytest.mark.parametrize(
    "dx, dy, heading, bearing",
    [(0.0, 1.0, 0.0, np.pi / 2), (1.0, 0.0, np.pi / 2, -np.pi / 2), (1.0, 1.0, np.pi / 4, 0.0),
     (-1.0, 0.0, 0.0, np.pi), (-1.0, -0.0, 0.0, np.pi), (1.0, 0.0, -np.pi, np.pi),
     (1.0, 0.0, 3 * np.pi, np.pi), (0.0, -2.0, 7.0, -np.pi / 2 - 7.0 + 2 * np.pi),
     (0.0, 0.0, 1.0, 0.0)],
)  # fmt: skip
def test_the_bearing_sensor_is_the_goal_seen_from_the_heading(dx, dy, heading, bearing):
    """Counter-clockwise from the heading, in (-pi, pi] (behind is +pi, never -pi); 0 at
    the goal itself."""
    b = goal_bearing_rad(dx, dy, heading)
    assert -np.pi < b <= np.pi
    assert b == pytest.approx(bearing, abs=1e-12)


def test_a_reading_carries_the_bearing_of_its_pose(params):
    sim = HopperSimulator(params, sim_config(settle_s=0.2, goal_x_m=-0.5, goal_y_m=0.2))
    try:
        r = sim.reading()
        j, heading = sim.physics.connection_point()
        assert r.heading_rad == heading and np.array_equal(r.j_xyz, j)
        direction = np.arctan2(0.2 - j[1], -0.5 - j[0])
        assert np.cos(r.bearing_rad) == pytest.approx(np.cos(direction - heading), abs=1e-12)
        assert np.sin(r.bearing_rad) == pytest.approx(np.sin(direction - heading), abs=1e-12)
    finally:
        sim.close()
