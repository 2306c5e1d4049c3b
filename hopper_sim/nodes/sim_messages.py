"""What the simulator node publishes, and how: its publishers, and a reading, a trial
status or a period's samples turned into their messages (``nodes.sim_node``'s ports of
``body.trial_loop.TrialLoop``).

The messages only recorders, viewers and monitors read go out as CDR bytes packed from
their values (``wire.cdr.packer``) or patched in place (``body_tf``, ``body_markers``):
rclpy's conversion of a message to C costs more than the message itself. The clock and
the goal distance, which the time sources and controllers read, are message objects.
"""

from __future__ import annotations

import math

from geometry_msgs.msg import Point, PoseStamped
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from std_msgs.msg import String
from tf2_msgs.msg import TFMessage
from visualization_msgs.msg import MarkerArray

from hopper_interfaces_msgs.msg import GoalDistance, RotorState, TipState, TrialStatus
from hopper_sim.body.command_filter import CommandFilter
from hopper_sim.body.robot_params import RobotParams
from hopper_sim.body.simulator import HopperSimulator, Reading, TipSample
from hopper_sim.common import contract
from hopper_sim.common.contract import WORLD_FRAME, Phase
from hopper_sim.common.ros_time import NS_PER_S, to_stamp
from hopper_sim.nodes.body_markers import BodyMarkers
from hopper_sim.nodes.body_tf import BodyStateMessages
from hopper_sim.ros import qos
from hopper_sim.wire.cdr import HEADER_FIELDS, packer

# The messages only recorders, viewers and monitors read, packed from their values
# (wire.cdr.packer), in these fields' order
_REJECTED = ("non_finite", "out_of_range", "stale", "foreign")
_PACK_STATUS = packer(TrialStatus, [
    *HEADER_FIELDS, "phase", "sim_time_s", "reason", "commands_applied",
    *(f"rejected_{k}" for k in _REJECTED),
])  # fmt: skip
_PACK_POSE = packer(PoseStamped, [
    *HEADER_FIELDS, *(f"pose.position.{c}" for c in "xyz"),
    *(f"pose.orientation.{c}" for c in "xyzw"),
])  # fmt: skip
_PACK_ROTOR = packer(
    RotorState, [*HEADER_FIELDS, "omega_rad_s", "angle_rad", "commanded_omega_rad_s"]
)
_PACK_TIP = packer(TipState, [
    *HEADER_FIELDS, *(f"{v}.{c}" for v in ("position", "velocity", "acceleration") for c in "xyz"),
])  # fmt: skip


class SimMessages:
    """The simulator's publishers, made on ``node`` (composed: its intra-process ones),
    and the messages of ``sim``'s trial; ``command_filter``'s counts go in the status."""

    def __init__(
        self, node, sim: HopperSimulator, robot: RobotParams, command_filter: CommandFilter
    ):
        self.sim, self.filter = sim, command_filter
        make = node.create_publisher
        self.pub_clock = make(Clock, contract.CLOCK, qos.STREAM)
        self.pub_pose = make(PoseStamped, contract.POSE, qos.STREAM)
        self.pub_tip = make(TipState, contract.TIP_STATE, qos.STREAM)
        self.pub_rotor = make(RotorState, contract.ROTOR_STATE, qos.STREAM)
        self.pub_goal = make(GoalDistance, contract.GOAL_DISTANCE, qos.CONTROL)
        self.pub_status = make(TrialStatus, contract.TRIAL_STATUS, qos.CONTROL)
        self.pub_markers = make(MarkerArray, contract.MARKERS, qos.STREAM)
        self.pub_urdf = make(String, contract.ROBOT_DESCRIPTION, qos.LATCHED)
        self.pub_joints = make(JointState, contract.JOINT_STATES, qos.STREAM)
        self.pub_tf = make(TFMessage, contract.TF, qos.STREAM)
        self.pub_tf_static = make(TFMessage, contract.TF_STATIC, qos.LATCHED)
        frames = sim.frames
        self.body_msgs = BodyStateMessages(frames.joint_names, frames.frame_pairs)
        self.markers = BodyMarkers(robot, sim.physics)
        # The reading's clock and goal distance, objects the time sources and controllers
        # read: one of each, updated every period (~3 us less a period than new ones; the
        # middleware and the composition take a message's bytes when it is published).
        # The goal distance is also what a lockstep wait sends again.
        self._clock_msg = Clock()
        cfg = sim.cfg
        self._goal_msg = GoalDistance(goal=Point(x=cfg.goal_x_m, y=cfg.goal_y_m, z=0.0))
        self._goal_msg.header.frame_id = WORLD_FRAME

    def publish_description(self, static_frames: bool) -> None:
        """The URDF, and with ``static_frames`` the fixed transforms (latched, once)."""
        self.pub_urdf.publish(String(data=self.sim.physics.urdf_text))
        if static_frames:
            self.pub_tf_static.publish(
                self.body_msgs.static_transforms(self.sim.frames.static_frames(), to_stamp(0))
            )

    def reading(self, r: Reading) -> None:
        """The clock, pose, rotor state, goal distance (and bearing) and status of
        reading ``r``."""
        st = to_stamp(r.stamp_ns)
        self._clock_msg.clock = st
        self.pub_clock.publish(self._clock_msg)
        # The pose and the rotor state as CDR bytes (as the sample streams): only a
        # recorder or a viewer reads them, and the objects cost ~10 us a period to build.
        sec, nsec = st.sec, st.nanosec
        x, y, z = r.j_xyz.tolist()  # floats (numpy's scalars pack one by one, slower)
        half = r.heading_rad / 2
        self.pub_pose.publish(
            _PACK_POSE(sec, nsec, WORLD_FRAME, x, y, z, 0.0, 0.0, math.sin(half), math.cos(half))
        )
        angle, omega = self.sim.physics.rotor_state()
        self.pub_rotor.publish(
            _PACK_ROTOR(sec, nsec, "motor", float(omega), float(angle), self.sim.omega_rad_s)
        )
        g = self._goal_msg
        g.header.stamp, g.distance_m, g.bearing_rad = st, float(r.distance_m), float(r.bearing_rad)
        self.pub_goal.publish(g)
        self.status(self.sim.phase, self.sim.reason)

    def resend_reading(self) -> None:
        """The last reading's goal distance again (a lockstep wait)."""
        self.pub_goal.publish(self._goal_msg)

    def status(self, phase: Phase, reason: str) -> None:
        # as CDR bytes from the values (only recorders and monitors read it): ~0.3 us
        # against ~6 us for the message object and its packing
        f, rejected = self.filter, self.filter.rejected
        sec, nsec = divmod(self.sim.stamp_ns(), NS_PER_S)
        self.pub_status.publish(
            _PACK_STATUS(
                sec, nsec, WORLD_FRAME, int(phase), self.sim.time_s(), reason, f.applied,
                *(rejected[k] for k in _REJECTED),
            )
        )  # fmt: skip

    def samples(self, samples: list[TipSample]) -> None:
        # The stream topics go out as CDR bytes, packed or patched in place (wire.cdr).
        # Each sample's body and markers as the body was at its stamp (the simulator read
        # them then), not as it is now, at the period's end.
        # (the samples' arrays as lists: packing numpy's scalars one by one cost ~1.6 us
        # of ~2.4 a tip state)
        for s in samples:
            sec, nsec = divmod(s.stamp_ns, NS_PER_S)
            p, v, a = s.position.tolist(), s.velocity.tolist(), s.acceleration.tolist()
            self.pub_tip.publish(_PACK_TIP(sec, nsec, WORLD_FRAME, *p, *v, *a))
            if s.body is not None:
                self.pub_joints.publish(self.body_msgs.joint_state(s.body))
                self.pub_tf.publish(self.body_msgs.transforms(s.body))
            if s.poses is not None:
                self.pub_markers.publish(self.markers.encode(s.stamp_ns, s.poses))
