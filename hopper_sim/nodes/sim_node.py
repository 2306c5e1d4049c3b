"""Simulator node: the curved beam hopper in PyBullet behind ROS 2 topics.

Publishes /clock, the pose, tip and rotor state, the goal distance (the robot's only
sensor), trial status, the URDF and markers; takes RotorCommand. The trial itself is
``body.simulator.HopperSimulator``; which command applies when (lockstep or real time),
the watchdog and the wall-time accounts are ``body.stepper.Stepper``. This node only
waits for the graph, moves messages and spins.
"""

from __future__ import annotations

import math
import sys
import time
from collections.abc import Callable

import rclpy
import yaml
from geometry_msgs.msg import Point, PoseStamped
from rclpy.duration import Duration
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from std_msgs.msg import String
from tf2_msgs.msg import TFMessage
from visualization_msgs.msg import MarkerArray

from hopper_interfaces_msgs.msg import (
    GoalDistance,
    RotorCommand,
    RotorState,
    TipState,
    TrialMetrics,
    TrialStatus,
)
from hopper_sim.body.command_filter import CommandFilter
from hopper_sim.body.native_step import NativeStepUnavailable
from hopper_sim.body.robot_params import load_robot_params
from hopper_sim.body.simulator import HopperSimulator, SimConfig
from hopper_sim.body.stepper import Mode, Stepper, Watchdog
from hopper_sim.common import contract, qos
from hopper_sim.common.cdr import HEADER_FIELDS, packer, reader
from hopper_sim.common.contract import Phase
from hopper_sim.common.intra_process import ComposableNode, IntraProcess
from hopper_sim.common.node_main import run_node
from hopper_sim.common.node_params import fail_parameter, node_parameters
from hopper_sim.common.param_spec import ParameterError
from hopper_sim.common.ros_time import NS_PER_S, to_stamp
from hopper_sim.nodes.body_markers import BodyMarkers
from hopper_sim.nodes.body_tf import BodyStateMessages
from hopper_sim.nodes.sim_params import SIM_SPECS

# At the end, time for reliable subscribers (the recorder) to acknowledge everything sent:
# a writer's unacknowledged samples die with it. 2 s lost the last 0.8 s of the stream
# topics in 1 of 80 campaign trials (two graphs at once: the recorder ~3 s behind); the
# wait ends as soon as all is acknowledged.
ACK_BUDGET_S = 15.0
RECORDER_STALL_S = 30.0  # wall s without the recorder's progress before it is not waited for
RESEND_PERIOD_S = 1.0  # lockstep: the reading is sent again while its answer is missing
# Lockstep: this many re-sent readings answered only by rejected commands end the trial
# (a controller whose range the simulator refuses would otherwise be waited on for ever).
REJECTED_RESENDS_LIMIT = 3
EXIT_TRIAL_FAILED = 4
# The messages only recorders, viewers and monitors read, packed from their values
# (common.cdr.packer), in these fields' order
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
_READ_COMMAND = reader(RotorCommand, [*HEADER_FIELDS[:2], "omega_rad_s", "controller"])
_READ_METRICS_STAMP = reader(TrialMetrics, HEADER_FIELDS[:2])
# Composed (one process, intra-process delivery): the command is there as soon as the
# reading has been delivered, so the loop never waits in the executor; it serves the other
# nodes' timers (the recorder's flush and discovery) and services this often in wall s.
# One round builds a wait set of every entity of the three nodes: ~1 ms here, 1.7-3.4 %
# of a composed trial at 0.05 s, 0.8 % at 0.1 s, 0.4 % at 0.25 s. An outside subscriber
# waits up to this for its matched event and a parameter service call for its answer:
# a quarter of a second of wall time, for a trial running ~25x faster than real time
# (docs/performance.md).
SERVE_PERIOD_S = 0.25


class SimNode(ComposableNode):
    def __init__(self, intra: IntraProcess | None = None):
        super().__init__(contract.SIM_NODE, intra=intra)
        p = self.p = node_parameters(self, SIM_SPECS)
        if p["omega_min_rad_s"] > p["omega_max_rad_s"]:
            fail_parameter(self, "parameter 'omega_min_rad_s' must not exceed 'omega_max_rad_s'")
        if len(p["wait_for_nodes"]) != len(p["wait_for_topics"]):
            fail_parameter(self, "parameters 'wait_for_nodes' and 'wait_for_topics' must pair up")
        try:
            robot = load_robot_params(p["model_file"] or None)
            cfg = SimConfig.from_params(p)
        except ParameterError as e:
            fail_parameter(self, str(e))
        try:
            self.sim = HopperSimulator(robot, cfg)
        except NativeStepUnavailable as e:
            fail_parameter(self, f"parameter 'physics_step' = native: {e}")
        command_filter = CommandFilter(
            p["omega_min_rad_s"], p["omega_max_rad_s"], log=self.get_logger().warning
        )
        self.stepper = Stepper(
            self.sim, command_filter, Mode(p["mode"]), p["command_timeout_s"], p["controller_node"]
        )
        self._make_publishers()
        self.create_subscription(
            RotorCommand, contract.ROTOR_COMMAND, self._on_command, qos.CONTROL, raw=True
        )
        # The recorder's live metrics say how far it has taken the trial (backpressure).
        self.create_subscription(
            TrialMetrics, contract.TRIAL_METRICS, self._on_recorder, qos.STREAM, raw=True
        )
        self._recorder_ns = -1
        self._hold_for_recorder = False
        self.pub_urdf.publish(String(data=self.sim.physics.urdf_text))
        frames = self.sim.frames
        self.body_msgs = BodyStateMessages(frames.joint_names, frames.frame_pairs)
        if p["state_rate_hz"]:
            self.pub_tf_static.publish(
                self.body_msgs.static_transforms(self.sim.frames.static_frames(), to_stamp(0))
            )
        self.executor_ = SingleThreadedExecutor()
        self.executor_.add_node(self)
        # The reading's clock and goal distance, objects the time sources and controllers
        # read: one of each, updated every period (~3 us less a period than new ones; the
        # middleware and the composition take a message's bytes when it is published).
        # The goal distance is also what a lockstep wait sends again.
        self._clock_msg = Clock()
        self._goal_msg = GoalDistance(goal=Point(x=p["goal_x_m"], y=p["goal_y_m"], z=0.0))
        self._goal_msg.header.frame_id = "world"
        self.markers = BodyMarkers(robot, self.sim.physics)
        self._trial_wall_s = 0.0
        self.failure = ""  # why the trial could not go on (Phase.FAILED)
        self.intra = intra  # composed: messages to the other nodes wait in it until _deliver
        # Composed: why the trial cannot go on because of another node in the process (its
        # recorder cannot write), or "" (checked once per control period).
        self.halt: Callable[[], str] | None = None

    def _make_publishers(self) -> None:
        self.pub_clock = self.create_publisher(Clock, contract.CLOCK, qos.STREAM)
        self.pub_pose = self.create_publisher(PoseStamped, contract.POSE, qos.STREAM)
        self.pub_tip = self.create_publisher(TipState, contract.TIP_STATE, qos.STREAM)
        self.pub_rotor = self.create_publisher(RotorState, contract.ROTOR_STATE, qos.STREAM)
        self.pub_goal = self.create_publisher(GoalDistance, contract.GOAL_DISTANCE, qos.CONTROL)
        self.pub_status = self.create_publisher(TrialStatus, contract.TRIAL_STATUS, qos.CONTROL)
        self.pub_markers = self.create_publisher(MarkerArray, contract.MARKERS, qos.STREAM)
        self.pub_urdf = self.create_publisher(String, contract.ROBOT_DESCRIPTION, qos.LATCHED)
        self.pub_joints = self.create_publisher(JointState, contract.JOINT_STATES, qos.STREAM)
        self.pub_tf = self.create_publisher(TFMessage, contract.TF, qos.STREAM)
        self.pub_tf_static = self.create_publisher(TFMessage, contract.TF_STATIC, qos.LATCHED)

    @property
    def filter(self) -> CommandFilter:
        return self.stepper.filter

    def _deliver(self) -> None:
        """Composed: hand what was published to the other nodes now, as the middleware
        would while this node waits (so a reading's status never counts its own answer)."""
        if self.intra is not None:
            self.intra.flush()

    def _halted(self) -> bool:
        if self.halt is not None and not self.failure:
            self.failure = self.halt()
        return bool(self.failure)

    def _spin(self, timeout_s: float) -> None:
        self._deliver()
        self.executor_.spin_once(timeout_sec=timeout_s)
        self._deliver()

    def _on_command(self, data: bytes) -> None:
        sec, nsec, omega, controller = _READ_COMMAND(data)  # its fields, not a message object
        st = self.stepper
        pinning = not st.controller
        st.offer(omega, sec * NS_PER_S + nsec, time.monotonic(), controller)
        if pinning and st.controller:
            self.get_logger().info(f"controller '{st.controller}' pinned: others are ignored")

    def _on_recorder(self, data: bytes) -> None:
        sec, nsec = _READ_METRICS_STAMP(data)  # the stamp alone, not the whole message
        self._recorder_ns = max(self._recorder_ns, sec * NS_PER_S + nsec)

    def _wait_for_recorder(self, until_ns: int, limit_s: float = RECORDER_STALL_S) -> None:
        """Lockstep: hold the trial until the recorder has taken the reading stamped
        ``until_ns``. Why: a lockstep simulator waits for its controller only; a recorder
        slower than the graph (two graphs on two cores) fell behind by more than the
        middleware keeps (a reader's 5,000 samples, a writer's history) and lost
        messages in 7 of 80 campaign trials. A recorder that makes no progress for
        ``limit_s`` (wall s) is not waited for again."""
        self._deliver()
        if not self._hold_for_recorder or self._recorder_ns >= until_ns or self._halted():
            return
        t0 = time.monotonic()
        while self._recorder_ns < until_ns and rclpy.ok():
            if time.monotonic() - t0 > limit_s:
                self.get_logger().warning(
                    f"the recorder took nothing past t = {self._recorder_ns / 1e9:.2f} s for "
                    f"{limit_s:g} s: not holding the trial for it any more"
                )
                self._hold_for_recorder = False
                break
            self._spin(0.05)
        self.stepper.wall.recorder_wait_s += time.monotonic() - t0

    # ------------------------------------------------------------------ publishing
    def _publish_reading(self, r) -> None:
        st = to_stamp(r.stamp_ns)
        self._clock_msg.clock = st
        self.pub_clock.publish(self._clock_msg)
        # The pose and the rotor state as CDR bytes (as the sample streams): only a
        # recorder or a viewer reads them, and the objects cost ~10 us a period to build.
        sec, nsec = st.sec, st.nanosec
        x, y, z = r.j_xyz.tolist()  # floats (numpy's scalars pack one by one, slower)
        half = r.heading_rad / 2
        self.pub_pose.publish(
            _PACK_POSE(sec, nsec, "world", x, y, z, 0.0, 0.0, math.sin(half), math.cos(half))
        )
        angle, omega = self.sim.physics.rotor_state()
        self.pub_rotor.publish(
            _PACK_ROTOR(sec, nsec, "motor", float(omega), float(angle), self.sim.omega_rad_s)
        )
        g = self._goal_msg
        g.header.stamp, g.distance_m = st, float(r.distance_m)
        self.pub_goal.publish(g)
        self._publish_status(self.sim.phase, self.sim.reason)

    def _publish_status(self, phase: Phase, reason: str) -> None:
        # as CDR bytes from the values (only recorders and monitors read it): ~0.3 us
        # against ~6 us for the message object and its packing
        f, rejected = self.filter, self.filter.rejected
        sec, nsec = divmod(self.sim.stamp_ns(), NS_PER_S)
        self.pub_status.publish(
            _PACK_STATUS(
                sec, nsec, "world", int(phase), self.sim.time_s(), reason, f.applied,
                *(rejected[k] for k in _REJECTED),
            )
        )  # fmt: skip

    def _publish_samples(self, samples) -> None:
        # The stream topics go out as CDR bytes, packed or patched in place (common.cdr):
        # rclpy's conversion of a message to C costs more than the sample itself.
        # Each sample's body and markers as the body was at its stamp (the simulator read
        # them then), not as it is now, at the period's end.
        # (the samples' arrays as lists: packing numpy's scalars one by one cost ~1.6 us
        # of ~2.4 a tip state)
        for s in samples:
            sec, nsec = divmod(s.stamp_ns, NS_PER_S)
            p, v, a = s.position.tolist(), s.velocity.tolist(), s.acceleration.tolist()
            self.pub_tip.publish(_PACK_TIP(sec, nsec, "world", *p, *v, *a))
            if s.body is not None:
                self.pub_joints.publish(self.body_msgs.joint_state(s.body))
                self.pub_tf.publish(self.body_msgs.transforms(s.body))
            if s.poses is not None:
                self.pub_markers.publish(self.markers.encode(s.stamp_ns, s.poses))

    # ------------------------------------------------------------------ start-up
    def _graph_ready(self) -> tuple[bool, str]:
        if self.stepper.mode is Mode.LOCKSTEP and self.count_publishers(contract.ROTOR_COMMAND) < 1:
            return False, "a controller publishing " + contract.ROTOR_COMMAND
        for node_name, topic in zip(
            self.p["wait_for_nodes"], self.p["wait_for_topics"], strict=True
        ):
            if topic == "*":
                wanted = [
                    t
                    for t, _ in self.get_topic_names_and_types()
                    if t not in contract.ROS_OWN_TOPICS and self.get_publishers_info_by_topic(t)
                ]
            else:
                wanted = [topic]
            for t in wanted:
                if node_name not in {i.node_name for i in self.get_subscriptions_info_by_topic(t)}:
                    return False, f"subscription of '{node_name}' to {t}"
        return True, ""

    def wait_for_graph(self) -> None:
        deadline = time.monotonic() + self.p["startup_timeout_s"]
        last_log = 0.0
        while True:
            if not rclpy.ok():  # stopped by a signal while waiting: nothing to run
                raise ExternalShutdownException
            ok, what = self._graph_ready()
            if ok:
                return
            if time.monotonic() > deadline:
                raise TimeoutError(
                    f"graph incomplete after {self.p['startup_timeout_s']} s: no {what}"
                )
            if time.monotonic() - last_log > 2.0:
                self.get_logger().info(f"waiting for {what}")
                last_log = time.monotonic()
            self._spin(0.05)

    # ------------------------------------------------------------------ main loops
    def run(self) -> int:
        self.wait_for_graph()
        lag = self.p["recorder_max_lag_s"]
        self._hold_for_recorder = bool(
            lag
            and self.stepper.mode is Mode.LOCKSTEP
            and self.count_publishers(contract.TRIAL_METRICS)
        )
        self._lag_ns = round(lag * 1e9)
        self.get_logger().info(f"starting trial: mode {self.p['mode']}, {self.p['duration_s']:g} s")
        t0 = time.monotonic()
        if self.stepper.mode is Mode.LOCKSTEP:
            self._run_lockstep()
        else:
            self._run_realtime()
        self._trial_wall_s = time.monotonic() - t0
        self._finish()
        return EXIT_TRIAL_FAILED if self.failure else 0

    def _run_lockstep(self) -> None:
        clock, wall = time.perf_counter, self.stepper.wall
        samples = []
        served = clock()
        while rclpy.ok() and not self._halted():
            self._wait_for_recorder(self.sim.stamp_ns() - self._lag_ns)
            t0 = clock()
            r = self.sim.reading()
            self._publish_reading(r)
            sent = clock()
            # The last period's tip states and markers go out while the controller works
            # on the reading (it runs in another process): this overlaps ~1 ms a period.
            self._publish_samples(samples)
            t1 = clock()
            wall.publish_s += t1 - t0
            if self.sim.phase is not Phase.RUNNING:
                return
            if not self._wait_for_command(r):
                return
            t2 = clock()
            samples = self.stepper.advance_lockstep()
            wall.wait_s += t2 - t1
            wall.round_trips_s.append(t2 - sent)
            wall.physics_s += clock() - t2
            if self.intra is not None and clock() - served > SERVE_PERIOD_S:
                self._spin(0.0)
                served = clock()

    def _wait_for_command(self, r) -> bool:
        """Spin until the command answering reading ``r`` came (False: shut down)."""
        self._deliver()
        waited_since = last_note = time.monotonic()
        rejected, rejected_resends = sum(self.filter.rejected.values()), 0
        while not self.stepper.ready:
            self._spin(0.5)
            now = time.monotonic()
            if not self.stepper.ready and now - last_note >= RESEND_PERIOD_S:
                last_note = now
                if sum(self.filter.rejected.values()) > rejected:
                    rejected_resends += 1
                    rejected = sum(self.filter.rejected.values())
                if rejected_resends >= REJECTED_RESENDS_LIMIT:
                    kinds = ", ".join(f"{k} {n}" for k, n in self.filter.rejected.items() if n)
                    self.failure = (
                        f"every command for step {r.step} (t = {r.time_s:.2f} s) was rejected "
                        f"({kinds}; accepted range [{self.p['omega_min_rad_s']:g}, "
                        f"{self.p['omega_max_rad_s']:g}] rad/s)"
                    )
                    return False
                self.get_logger().warning(
                    f"lockstep: waiting {now - waited_since:.0f} s for the command of step "
                    f"{r.step} (t = {r.time_s:.2f} s); re-sending the reading"
                )
                self.pub_goal.publish(self._goal_msg)
                self._publish_status(Phase.WAITING, "waiting for command")
            if not rclpy.ok():
                return False
        return True

    def _run_realtime(self) -> None:
        rtf = self.p["real_time_factor"]
        wall0 = time.monotonic()
        self.stepper.start_realtime(wall0)
        while rclpy.ok() and not self._halted():
            r = self.sim.reading()
            self._publish_reading(r)
            if self.sim.phase is not Phase.RUNNING:
                return
            self._deliver()  # composed: now, even in a period that runs late
            target = wall0 + (r.time_s + self.p["control_dt_s"]) / rtf
            while (remaining := target - time.monotonic()) > 0:
                self._spin(min(remaining, 0.01))
            omega, event = self.stepper.realtime_command(time.monotonic())
            if event is Watchdog.TIMED_OUT:
                timeout = self.p["command_timeout_s"]
                self.get_logger().warning(f"no rotor command for {timeout:g} s: rotor stopped")
                self._publish_status(Phase.COMMAND_TIMEOUT, "command_timeout")
            elif event is Watchdog.RESUMED:
                self.get_logger().info("fresh rotor commands: resuming")
            self._publish_samples(self.sim.advance(omega))
            self._deliver()

    def _finish(self) -> None:
        if not rclpy.ok():  # stopped by a signal: the context is gone, nothing to send
            return
        phase, reason = (
            (Phase.FAILED, self.failure) if self.failure else (self.sim.phase, self.sim.reason)
        )
        self._publish_status(phase, reason)
        # the recorder takes the trial's end before the simulator's writers go away
        self._wait_for_recorder(self.sim.stamp_ns(), limit_s=ACK_BUDGET_S)
        log = self.get_logger().error if self.failure else self.get_logger().info
        log(f"trial over: {phase.name.lower()}: {reason}")
        report = self.stepper.wall.report(self.sim.time_s(), self._trial_wall_s)
        self.get_logger().info("wall time: " + ", ".join(f"{k} {v:.3f}" for k, v in report.items()))
        if self.p["timing_file"]:
            with open(self.p["timing_file"], "w") as f:
                yaml.safe_dump(report, f, sort_keys=False)
        # Let reliable subscribers (the recorder) take the last messages of every topic.
        self._deliver()
        deadline = time.monotonic() + ACK_BUDGET_S
        for pub in self.publishers:
            left = max(0.0, deadline - time.monotonic())
            pub.wait_for_all_acked(timeout=Duration(nanoseconds=int(left * 1e9)))

    def close(self) -> None:
        self.sim.close()
        self.executor_.shutdown()
        self.destroy_node()


def main() -> int:
    return run_node(contract.SIM_NODE, SimNode, SimNode.run, SimNode.close)


if __name__ == "__main__":
    sys.exit(main())
