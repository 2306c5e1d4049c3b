"""Simulator node: the curved beam hopper in PyBullet behind ROS 2 topics.

Thin adapter over ``hopper_sim.simulator``. Publishes /clock, the pose, tip and rotor
state, the goal distance (the robot's only sensor), trial status, the URDF and markers;
takes RotorCommand. Lockstep mode (default) waits for the command answering each reading;
realtime mode runs against the wall clock and holds the latest valid command.
"""

from __future__ import annotations

import math
import sys
import time

import numpy as np
import rclpy
from geometry_msgs.msg import Point, PoseStamped
from rclpy.duration import Duration
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.node import Node
from rosgraph_msgs.msg import Clock
from std_msgs.msg import String
from visualization_msgs.msg import MarkerArray

from hopper_interfaces_msgs.msg import GoalDistance, RotorCommand, RotorState, TipState, TrialStatus
from hopper_sim import qos, topics
from hopper_sim.body_markers import BodyMarkers
from hopper_sim.command_filter import CommandFilter
from hopper_sim.node_main import run_node
from hopper_sim.node_params import fail_parameter, node_parameters
from hopper_sim.param_spec import ParameterError
from hopper_sim.robot_params import load_robot_params
from hopper_sim.ros_time import stamp_ns, to_stamp
from hopper_sim.sim_params import SIM_SPECS
from hopper_sim.simulator import (
    PHASE_FINISHED,
    PHASE_RUNNING,
    PHASE_UNSTABLE,
    HopperSimulator,
    SimConfig,
)

PHASE_CODE = {
    PHASE_RUNNING: TrialStatus.PHASE_RUNNING,
    PHASE_UNSTABLE: TrialStatus.PHASE_UNSTABLE,
    PHASE_FINISHED: TrialStatus.PHASE_FINISHED,
}
_IGNORED_TOPICS = {"/rosout", "/parameter_events"}
ACK_BUDGET_S = 2.0  # at the end, time for reliable subscribers to acknowledge


class SimNode:
    def __init__(self):
        self.node = Node("hopper_sim", automatically_declare_parameters_from_overrides=True)
        self.log = self.node.get_logger()
        p = self.p = node_parameters(self.node, SIM_SPECS)
        if p["omega_min_rad_s"] > p["omega_max_rad_s"]:
            fail_parameter(
                self.node, "parameter 'omega_min_rad_s' must not exceed 'omega_max_rad_s'"
            )
        try:
            robot = load_robot_params(p["model_file"] or None)
            cfg = SimConfig(
                physics_dt_s=p["physics_dt_s"],
                control_dt_s=p["control_dt_s"],
                duration_s=p["duration_s"],
                goal_x_m=p["goal_x_m"],
                goal_y_m=p["goal_y_m"],
                tip_rate_hz=p["tip_rate_hz"],
                gravity_ramp_s=p["gravity_ramp_s"],
                settle_s=p["settle_s"],
                omega_max_rad_s=max(abs(p["omega_min_rad_s"]), abs(p["omega_max_rad_s"])),
            )
            cfg.steps_per_control()
            cfg.steps_per_tip_sample()
        except ParameterError as e:
            fail_parameter(self.node, str(e))
        self.robot = robot
        self.sim = HopperSimulator(robot, cfg)
        self.filter = CommandFilter(
            p["omega_min_rad_s"], p["omega_max_rad_s"], log=self.log.warning
        )
        self.marker_every = (
            max(1, round(p["tip_rate_hz"] / p["marker_rate_hz"])) if p["marker_rate_hz"] else 0
        )
        n = self.node
        self.pub_clock = n.create_publisher(Clock, topics.CLOCK, qos.STREAM)
        self.pub_pose = n.create_publisher(PoseStamped, topics.POSE, qos.STREAM)
        self.pub_tip = n.create_publisher(TipState, topics.TIP_STATE, qos.STREAM)
        self.pub_rotor = n.create_publisher(RotorState, topics.ROTOR_STATE, qos.STREAM)
        self.pub_goal = n.create_publisher(GoalDistance, topics.GOAL_DISTANCE, qos.CONTROL)
        self.pub_status = n.create_publisher(TrialStatus, topics.TRIAL_STATUS, qos.CONTROL)
        self.pub_markers = n.create_publisher(MarkerArray, topics.MARKERS, qos.STREAM)
        self.pub_urdf = n.create_publisher(String, topics.ROBOT_DESCRIPTION, qos.LATCHED)
        self.sub_cmd = n.create_subscription(
            RotorCommand, topics.ROTOR_COMMAND, self._on_command, qos.CONTROL
        )
        self.pub_urdf.publish(String(data=self.sim.physics.urdf_text))
        self.executor = SingleThreadedExecutor()
        self.executor.add_node(n)
        self.pending: RotorCommand | None = None  # lockstep: command for the current step
        self.latest_omega = 0.0  # realtime: last valid command
        self.last_cmd_wall = None
        self.timed_out = False
        self.newest_cmd_ns = 0
        self._last_goal: GoalDistance | None = None
        self._sample_count = 0
        self._tip_msg = TipState()
        self._tip_msg.header.frame_id = "world"
        self.markers = BodyMarkers(robot, self.sim.physics)
        # Where the wall time goes (reported at the end; the benchmark reads it).
        self.wall = {"physics": 0.0, "publish": 0.0, "wait": 0.0}
        self.round_trips_s: list[float] = []  # lockstep: reading out -> command in, per step

    # ------------------------------------------------------------------ commands
    def _on_command(self, msg: RotorCommand) -> None:
        got = stamp_ns(msg.header.stamp)
        if self.p["mode"] == "lockstep":
            # only the answer to the current reading is ever applied
            current = self.sim.stamp_ns()
            if self.filter.accept(msg.omega_rad_s, got, current, current):
                self.pending = msg
        elif self.filter.accept(msg.omega_rad_s, got, self.newest_cmd_ns):
            # real time: a command older than the newest one applied is stale
            self.newest_cmd_ns = got
            self.latest_omega = msg.omega_rad_s
            self.last_cmd_wall = time.monotonic()

    # ------------------------------------------------------------------ publishing
    def _publish_reading(self, r) -> None:
        st = to_stamp(r.stamp_ns)
        self.pub_clock.publish(Clock(clock=st))
        pose = PoseStamped()
        pose.header.stamp, pose.header.frame_id = st, "world"
        pose.pose.position = Point(x=float(r.j_xyz[0]), y=float(r.j_xyz[1]), z=float(r.j_xyz[2]))
        pose.pose.orientation.z = math.sin(r.heading_rad / 2)
        pose.pose.orientation.w = math.cos(r.heading_rad / 2)
        self.pub_pose.publish(pose)
        angle, omega = self.sim.physics.rotor_state()
        rs = RotorState(
            omega_rad_s=float(omega),
            angle_rad=float(angle),
            commanded_omega_rad_s=self.sim.omega_rad_s,
        )
        rs.header.stamp, rs.header.frame_id = st, "motor"
        self.pub_rotor.publish(rs)
        g = GoalDistance(
            distance_m=float(r.distance_m),
            goal=Point(x=self.p["goal_x_m"], y=self.p["goal_y_m"], z=0.0),
        )
        g.header.stamp, g.header.frame_id = st, "world"
        self._last_goal = g
        self.pub_goal.publish(g)
        self._publish_status(self.sim.phase, self.sim.reason)

    def _publish_status(self, phase: str, reason: str, code: int | None = None) -> None:
        s = TrialStatus(
            phase=PHASE_CODE.get(phase, TrialStatus.PHASE_FAILED) if code is None else code,
            sim_time_s=self.sim.time_s(),
            reason=reason,
            commands_applied=self.filter.applied,
            rejected_non_finite=self.filter.rejected["non_finite"],
            rejected_out_of_range=self.filter.rejected["out_of_range"],
            rejected_stale=self.filter.rejected["stale"],
        )
        s.header.stamp, s.header.frame_id = to_stamp(self.sim.stamp_ns()), "world"
        self.pub_status.publish(s)

    def _publish_samples(self, samples) -> None:
        # One TipState reused: publish() serializes at once, and building a fresh message
        # (nested Point/Vector3 constructors) cost more than publishing it.
        m = self._tip_msg
        pos, vel, acc = m.position, m.velocity, m.acceleration
        for s in samples:
            self._sample_count += 1
            st = to_stamp(s.stamp_ns)
            m.header.stamp = st
            pos.x, pos.y, pos.z = s.position.tolist()
            vel.x, vel.y, vel.z = s.velocity.tolist()
            acc.x, acc.y, acc.z = s.acceleration.tolist()
            self.pub_tip.publish(m)
            if self.marker_every and self._sample_count % self.marker_every == 0:
                self.pub_markers.publish(self.markers.update(st))

    # ------------------------------------------------------------------ start-up
    def _graph_ready(self) -> tuple[bool, str]:
        n = self.node
        if self.p["mode"] == "lockstep" and n.count_publishers(topics.ROTOR_COMMAND) < 1:
            return False, "a controller publishing " + topics.ROTOR_COMMAND
        for want in filter(None, (w.strip() for w in self.p["wait_for_subscriptions"].split(","))):
            node_name, _, topic = want.partition("@")
            if topic in ("", "*"):
                wanted = [
                    t
                    for t, _ in n.get_topic_names_and_types()
                    if t not in _IGNORED_TOPICS and n.get_publishers_info_by_topic(t)
                ]
            else:
                wanted = [topic]
            for t in wanted:
                if node_name not in {i.node_name for i in n.get_subscriptions_info_by_topic(t)}:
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
                self.log.info(f"waiting for {what}")
                last_log = time.monotonic()
            self.executor.spin_once(timeout_sec=0.05)

    # ------------------------------------------------------------------ main loops
    def run(self) -> int:
        self.wait_for_graph()
        self.log.info(f"starting trial: mode {self.p['mode']}, {self.p['duration_s']:g} s")
        if self.p["mode"] == "lockstep":
            self._run_lockstep()
        else:
            self._run_realtime()
        self._finish()
        return 0

    def _run_lockstep(self) -> None:
        clock = time.perf_counter
        samples = []
        while rclpy.ok():
            t0 = clock()
            r = self.sim.reading()
            self._publish_reading(r)
            sent = clock()
            # The last period's tip states and markers go out while the controller works
            # on the reading (it runs in another process): this overlaps ~1 ms a period.
            self._publish_samples(samples)
            t1 = clock()
            self.wall["publish"] += t1 - t0
            if self.sim.phase != PHASE_RUNNING:
                return
            waited_since = time.monotonic()
            last_note = waited_since
            while self.pending is None:
                self.executor.spin_once(timeout_sec=0.5)
                now = time.monotonic()
                if self.pending is None and now - last_note >= 1.0:
                    last_note = now
                    self.log.warning(
                        f"lockstep: waiting {now - waited_since:.0f} s for the command of step "
                        f"{r.step} (t = {r.time_s:.2f} s); re-sending the reading"
                    )
                    self.pub_goal.publish(self._last_goal)
                    self._publish_status("", "waiting for command", TrialStatus.PHASE_WAITING)
                if not rclpy.ok():
                    return
            t2 = clock()
            omega, self.pending = self.pending.omega_rad_s, None
            samples = self.sim.advance(omega)
            self.wall["wait"] += t2 - t1
            self.round_trips_s.append(t2 - sent)
            self.wall["physics"] += clock() - t2

    def _run_realtime(self) -> None:
        rtf = self.p["real_time_factor"]
        wall0 = time.monotonic()
        timeout = self.p["command_timeout_s"]
        self.last_cmd_wall = wall0
        while rclpy.ok():
            r = self.sim.reading()
            self._publish_reading(r)
            if self.sim.phase != PHASE_RUNNING:
                return
            target = wall0 + (r.time_s + self.p["control_dt_s"]) / rtf
            while True:
                remaining = target - time.monotonic()
                if remaining <= 0:
                    break
                self.executor.spin_once(timeout_sec=min(remaining, 0.01))
            stale = time.monotonic() - self.last_cmd_wall > timeout
            if stale and not self.timed_out:
                self.log.warning(f"no rotor command for {timeout:g} s: rotor stopped")
                self._publish_status("", "command_timeout", TrialStatus.PHASE_COMMAND_TIMEOUT)
            elif self.timed_out and not stale:
                self.log.info("fresh rotor commands: resuming")
            self.timed_out = stale
            self._publish_samples(self.sim.advance(0.0 if stale else self.latest_omega))

    def _finish(self) -> None:
        if not rclpy.ok():  # stopped by a signal: the context is gone, nothing to send
            return
        self._publish_status(self.sim.phase, self.sim.reason)
        self.log.info(f"trial over: {self.sim.phase}: {self.sim.reason}")
        w = self.wall
        self.log.info(
            f"wall time: physics {w['physics']:.2f} s, publishing {w['publish']:.2f} s, "
            f"waiting for commands {w['wait']:.2f} s (sim time {self.sim.time_s():.2f} s)"
        )
        if self.round_trips_s:
            rt = np.percentile(self.round_trips_s, [50, 99]) * 1e3
            self.log.info(f"control round trip: median {rt[0]:.3f} ms, p99 {rt[1]:.3f} ms")
        # Let reliable subscribers (the recorder) take the last messages: 2 s in all.
        deadline = time.monotonic() + ACK_BUDGET_S
        for pub in (self.pub_status, self.pub_goal, self.pub_tip, self.pub_pose, self.pub_clock):
            left = max(0.0, deadline - time.monotonic())
            pub.wait_for_all_acked(timeout=Duration(nanoseconds=int(left * 1e9)))

    def close(self) -> None:
        self.sim.close()
        self.executor.shutdown()
        self.node.destroy_node()


def main() -> int:
    return run_node("hopper_sim", SimNode, SimNode.run, SimNode.close)


if __name__ == "__main__":
    sys.exit(main())
