"""PyBullet physics of the curved beam hopper (no rclpy).

One ``HopperPhysics`` owns one PyBullet DIRECT client. Each physics step it applies
- the beam's spring joints: tau = -k q - c qdot (Table 1 springs, assumed damping),
- the ground contact model of Eqs. 2-7 at G1..G4 as external forces (PyBullet's own
  ground contact is switched off for the foot),
and the rotor runs under PyBullet's velocity motor at the commanded omega. The rest of the
body does collide with a ground plane: any such contact is the paper's instability
("the tip of the beam will hit the ground") and ends the trial.
PyBullet behaviour this relies on: positions after stepSimulation need forward kinematics, default
damping is removed, joint motors are disabled before torque control.

The springs and the contact are computed either by the native step (``native_step``: a
PyBullet plugin inside stepSimulation, the default) or by ``_step_python`` below, the
readable reference. Both give bit-identical trajectories (tests/unit/test_native_step.py).
"""

from __future__ import annotations

import math
import os
import tempfile
from dataclasses import dataclass

import numpy as np

from hopper_sim.body.contact import GroundContact
from hopper_sim.body.native_step import NativeStep, PhysicsStep
from hopper_sim.body.robot_description import (
    connection_point_foot_frame,
    contact_points_foot_frame,
    spring_joints,
    urdf,
)
from hopper_sim.body.robot_params import RobotParams
from hopper_sim.common.lazy_pybullet import pb
from hopper_sim.common.param_spec import role_file

GRAVITY_M_S2 = 9.81
# Gravity is raised in steps of this many physics steps during the settle (10 ms at
# the sim node's step, 0.5 ms: g/400 per step over a 4 s ramp, far below any transient
# that matters).
_RAMP_CHUNK_STEPS = 20


def sim_physics_dt_s() -> float:
    """The physics step (s) every trial runs with: sim_node.yaml's ``physics_dt_s``."""
    return float(role_file("sim")["physics_dt_s"])


@dataclass
class Instability:
    time_s: float
    link: str


class HopperPhysics:
    def __init__(
        self,
        params: RobotParams,
        physics_dt_s: float,
        instability_check_every: int = 8,
        fixed_foot: bool = False,
        rotor_start_angle_rad: float = 0.0,
        physics_step: PhysicsStep = PhysicsStep.NATIVE,
    ):
        self.params = params
        self.physics_step = PhysicsStep(physics_step)
        self.dt = float(physics_dt_s)
        self.check_every = int(instability_check_every)
        self.fixed_foot = fixed_foot  # tests and modal analysis: foot welded to the world
        self.rotor_start_angle_rad = float(rotor_start_angle_rad)  # a start state (calibration)
        self.urdf_text = urdf(params)
        self.cid = pb.connect(pb.DIRECT)
        self._build()

    # ------------------------------------------------------------------ construction
    def _build(self) -> None:
        c = self.cid
        pb.resetSimulation(physicsClientId=c)
        pb.setGravity(0, 0, -GRAVITY_M_S2, physicsClientId=c)
        pb.setTimeStep(self.dt, physicsClientId=c)
        pb.setPhysicsEngineParameter(deterministicOverlappingPairs=1, physicsClientId=c)
        plane_shape = pb.createCollisionShape(pb.GEOM_PLANE, physicsClientId=c)
        self.plane = pb.createMultiBody(0, plane_shape, physicsClientId=c)
        self.body = self._load_urdf()
        self._index_links()
        self._configure_dynamics()
        # Contact points relative to the base's centre of mass (PyBullet's base frame).
        dyn = pb.getDynamicsInfo(self.body, -1, physicsClientId=c)
        com_local = np.array(dyn[3])
        # the base's inertial offset is fixed: link_poses (50 + 25 Hz) composes with it
        self._com_to_base = pb.invertTransform(dyn[3], dyn[4])
        self.g_rel = [tuple(g - com_local) for g in contact_points_foot_frame(self.params)]
        self.j_rel = connection_point_foot_frame(self.params) - com_local
        self.contact = GroundContact(self.params.ground, 4)
        self.native = self._attach_native() if self.physics_step is PhysicsStep.NATIVE else None
        self.step_count = 0
        self.omega_cmd = 0.0
        self.instability: Instability | None = None
        if self.rotor_start_angle_rad:
            pb.resetJointState(self.body, self.rotor_idx, self.rotor_start_angle_rad, 0.0, c)
        self.set_rotor_omega(0.0)

    def _load_urdf(self) -> int:
        with tempfile.NamedTemporaryFile("w", suffix=".urdf", delete=False) as f:
            f.write(self.urdf_text)
            path = f.name
        try:
            return pb.loadURDF(
                path,
                [0, 0, 0],
                [0, 0, 0, 1],
                useFixedBase=self.fixed_foot,
                flags=pb.URDF_USE_INERTIA_FROM_FILE,
                physicsClientId=self.cid,
            )
        finally:
            os.unlink(path)

    def _index_links(self) -> None:
        """Joint and link indices by name: the springs, the rotor, the motor (the tip)."""
        names = {}
        for j in range(pb.getNumJoints(self.body, physicsClientId=self.cid)):
            info = pb.getJointInfo(self.body, j, physicsClientId=self.cid)
            names[info[1].decode()] = j
            names["link:" + info[12].decode()] = j
        self.link_names = {-1: "foot"}
        self.link_names.update({v: k[5:] for k, v in names.items() if k.startswith("link:")})
        self.springs = spring_joints(self.params)
        self.spring_idx = [names[s.name] for s in self.springs]
        self.spring_k = [s.stiffness_n_m_per_rad for s in self.springs]
        self.damping = self.params.joint_damping_n_m_s_per_rad
        self.rotor_idx = names["rotor_joint"]
        self.tip_link = names["link:motor"]

    def _configure_dynamics(self) -> None:
        """No default damping, no joint motors on the springs, no PyBullet foot contact."""
        c = self.cid
        for link in [-1, *range(pb.getNumJoints(self.body, physicsClientId=c))]:
            pb.changeDynamics(
                self.body,
                link,
                linearDamping=0.0,
                angularDamping=0.0,
                jointDamping=0.0,
                physicsClientId=c,
            )
        # Velocity motors off on the spring joints: their torque is ours alone. (PyBullet's
        # PD_CONTROL would compute the same spring in C++, but it made stepSimulation ~6x
        # slower here: measured 90+ us against 14 us per step.)
        pb.setJointMotorControlArray(
            self.body, self.spring_idx, pb.VELOCITY_CONTROL, forces=[0.0] * 8, physicsClientId=c
        )
        pb.setCollisionFilterPair(self.body, self.plane, -1, -1, 0, physicsClientId=c)

    def _attach_native(self) -> NativeStep:
        c, g = self.cid, self.contact
        q_u = [pb.getJointInfo(self.body, j, physicsClientId=c)[3:5] for j in self.spring_idx]
        ground = (g.kx, g.ky, g.kz, g.dx, g.dy, g.dz)
        return NativeStep(c, self.body, q_u, self.spring_k, self.damping, ground, self.g_rel)

    def close(self) -> None:
        if self.cid is not None and pb.isConnected(self.cid):
            pb.disconnect(self.cid)
        self.cid = None

    # ------------------------------------------------------------------ control
    def set_rotor_omega(self, omega_rad_s: float) -> None:
        """Impose the rotor angular velocity (the paper's omega), within the motor torque."""
        self.omega_cmd = float(omega_rad_s)
        pb.setJointMotorControl2(
            self.body,
            self.rotor_idx,
            pb.VELOCITY_CONTROL,
            targetVelocity=self.omega_cmd,
            force=self.params.rotor_max_torque_n_m,
            physicsClientId=self.cid,
        )

    @property
    def time_s(self) -> float:
        return self.step_count * self.dt

    def settle(self, ramp_s: float, hold_s: float) -> bool:
        """Quasi-static settle with the rotor off: gravity ramped linearly from 0 to g
        over ``ramp_s`` (s), then ``hold_s`` (s) at full g. Returns False on instability.

        Why: the URDF is the beam's unloaded shape. Released under full gravity at once,
        the beam overshoots to about twice its static sag, and bodies that stand at rest
        (rotor 15-17 mm above the ground) touched the ground within 0.16 s. A ramp well
        slower than the beam's first mode (a few Hz) leaves the static deflection only
        (tested against a static solve in the tests).
        """
        n_ramp = round(ramp_s / self.dt)
        done = 0
        while done < n_ramp:
            n = min(_RAMP_CHUNK_STEPS, n_ramp - done)
            g = GRAVITY_M_S2 * (done + n) / n_ramp
            pb.setGravity(0, 0, -g, physicsClientId=self.cid)
            if not self.step(n):
                return False
            done += n
        pb.setGravity(0, 0, -GRAVITY_M_S2, physicsClientId=self.cid)
        return self.step(round(hold_s / self.dt))

    # ------------------------------------------------------------------ stepping
    def step(self, n: int = 1) -> bool:
        """Advance ``n`` physics steps; stop early and return False on instability."""
        if self.native is None:
            return self._step_python(n)
        c, stepsim = self.cid, pb.stepSimulation
        for _ in range(n):
            if self.instability is not None:
                return False
            stepsim(physicsClientId=c)  # the plugin applies the springs and the contact
            self.step_count += 1
            if not self.fixed_foot and self.step_count % self.check_every == 0:
                self._check_instability()
        return self.instability is None

    def _step_python(self, n: int) -> bool:
        """The reference step: the springs and Eqs. 2-7 computed here, then stepSimulation."""
        c, body, contact, g_rel = self.cid, self.body, self.contact, self.g_rel
        getpos, getvel = pb.getBasePositionAndOrientation, pb.getBaseVelocity
        matrix, apply_force = pb.getMatrixFromQuaternion, pb.applyExternalForce
        apply_torque = pb.applyExternalTorque
        joint_states, motor_array = pb.getJointStates, pb.setJointMotorControlArray
        spring_idx, spring_k, damp = self.spring_idx, self.spring_k, self.damping
        world, torque_ctl, stepsim = pb.WORLD_FRAME, pb.TORQUE_CONTROL, pb.stepSimulation
        for _ in range(n):
            if self.instability is not None:
                return False
            pos, orn = getpos(body, physicsClientId=c)
            px, py, pz = pos
            (vx, vy, vz), (wx, wy, wz) = getvel(body, physicsClientId=c)
            r00, r01, r02, r10, r11, r12, r20, r21, r22 = matrix(orn)
            # The four contact forces as one wrench at the centre of mass: two calls
            # instead of four (checked: one step from the same state is bit-identical).
            fx = fy = fz = tx = ty = tz = 0.0
            for i in range(4):
                gx, gy, gz = g_rel[i]
                rx = r00 * gx + r01 * gy + r02 * gz
                ry = r10 * gx + r11 * gy + r12 * gz
                rz = r20 * gx + r21 * gy + r22 * gz
                ax, ay, az = contact.force(
                    i,
                    px + rx,
                    py + ry,
                    pz + rz,
                    vx + wy * rz - wz * ry,
                    vy + wz * rx - wx * rz,
                    vz + wx * ry - wy * rx,
                )
                fx += ax
                fy += ay
                fz += az
                tx += ry * az - rz * ay
                ty += rz * ax - rx * az
                tz += rx * ay - ry * ax
            if fx or fy or fz:
                apply_force(body, -1, (fx, fy, fz), pos, world, physicsClientId=c)
                apply_torque(body, -1, (tx, ty, tz), world, physicsClientId=c)
            states = joint_states(body, spring_idx, physicsClientId=c)
            taus = [-k * s[0] - damp * s[1] for k, s in zip(spring_k, states, strict=True)]
            motor_array(body, spring_idx, torque_ctl, forces=taus, physicsClientId=c)
            stepsim(physicsClientId=c)
            self.step_count += 1
            if not self.fixed_foot and self.step_count % self.check_every == 0:
                self._check_instability()
        return self.instability is None

    def _check_instability(self) -> None:
        hits = pb.getContactPoints(self.body, self.plane, physicsClientId=self.cid)
        if hits:
            link = self.link_names.get(hits[0][3], str(hits[0][3]))
            self.instability = Instability(self.time_s, link)

    # ------------------------------------------------------------------ state
    def connection_point(self) -> tuple[np.ndarray, float]:
        """World position of J (beam-foot connection point) and the foot heading (rad)."""
        pos, orn = pb.getBasePositionAndOrientation(self.body, physicsClientId=self.cid)
        rot = np.array(pb.getMatrixFromQuaternion(orn)).reshape(3, 3)
        j = np.array(pos) + rot @ self.j_rel
        return j, math.atan2(rot[1, 0], rot[0, 0])

    def base_pose(self):
        return pb.getBasePositionAndOrientation(self.body, physicsClientId=self.cid)

    def tip_state(self) -> tuple[np.ndarray, np.ndarray]:
        """World position and velocity of the beam tip (the motor link's frame origin)."""
        st = pb.getLinkState(
            self.body,
            self.tip_link,
            computeLinkVelocity=1,
            computeForwardKinematics=1,
            physicsClientId=self.cid,
        )
        (cx, cy, cz), (fx, fy, fz) = st[0], st[4]
        (vx, vy, vz), (wx, wy, wz) = st[6], st[7]
        rx, ry, rz = fx - cx, fy - cy, fz - cz
        # v_frame = v_com + w x r, written out: np.cross costs ~60 us on three numbers,
        # and this runs at the tip rate (100 Hz sim time).
        v = np.array((vx + wy * rz - wz * ry, vy + wz * rx - wx * rz, vz + wx * ry - wy * rx))
        return np.array(st[4]), v

    def rotor_state(self) -> tuple[float, float]:
        """Rotor angle (wrapped to [0, 2 pi)) and measured angular velocity."""
        q, qd = pb.getJointState(self.body, self.rotor_idx, physicsClientId=self.cid)[:2]
        return q % (2 * math.pi), qd

    def link_poses(self) -> list[tuple[str, tuple, tuple]]:
        """(link name, world position, quaternion) of every link frame, base first."""
        pos, orn = pb.getBasePositionAndOrientation(self.body, physicsClientId=self.cid)
        # base frame = COM frame composed with the inverse of the inertial offset
        bpos, born = pb.multiplyTransforms(pos, orn, *self._com_to_base)
        out = [("foot", bpos, born)]
        n = pb.getNumJoints(self.body, physicsClientId=self.cid)
        states = pb.getLinkStates(
            self.body, list(range(n)), computeForwardKinematics=1, physicsClientId=self.cid
        )
        for i, st in enumerate(states):
            out.append((self.link_names[i], st[4], st[5]))
        return out

    def joint_positions(self) -> list[float]:
        return [
            s[0] for s in pb.getJointStates(self.body, self.spring_idx, physicsClientId=self.cid)
        ]

    def contact_normal_forces(self) -> list[float]:
        """Normal force on G1..G4 now (recomputed without changing the contact state)."""
        (px, py, pz), orn = pb.getBasePositionAndOrientation(self.body, physicsClientId=self.cid)
        (vx, vy, vz), w = pb.getBaseVelocity(self.body, physicsClientId=self.cid)
        rot = np.array(pb.getMatrixFromQuaternion(orn)).reshape(3, 3)
        out = []
        for g in self.g_rel:
            r = rot @ np.array(g)
            z = pz + r[2]
            vz_p = vz + (np.cross(w, r))[2]
            fz = -self.contact.kz * z - self.contact.dz * vz_p
            out.append(max(0.0, fz) if z <= 0 else 0.0)
        return out

    def total_mass_kg(self) -> float:
        n = pb.getNumJoints(self.body, physicsClientId=self.cid)
        return sum(
            pb.getDynamicsInfo(self.body, i, physicsClientId=self.cid)[0] for i in range(-1, n)
        )
