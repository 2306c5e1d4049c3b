"""Watch a running trial from outside the graph (for run_demo's progress line)."""

from __future__ import annotations

import threading
import time

import rclpy
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor

from hopper_interfaces_msgs.msg import GoalDistance, RotorState, TrialStatus
from hopper_sim import topics


class TrialMonitor:
    def __init__(self, domain_id: int):
        self.context = Context()
        rclpy.init(context=self.context, domain_id=domain_id)
        self.node = rclpy.create_node("hopper_demo_monitor", context=self.context)
        self.sim_time_s = 0.0
        self.distance_m = float("nan")
        self.omega_rad_s = float("nan")
        self.min_distance_m = float("inf")
        self.sum_distance, self.readings = 0.0, 0
        self.status: TrialStatus | None = None
        self.node.create_subscription(
            GoalDistance, topics.GOAL_DISTANCE, self._on_goal, topics.CONTROL
        )
        self.node.create_subscription(RotorState, topics.ROTOR_STATE, self._on_rotor, topics.STREAM)
        self.node.create_subscription(
            TrialStatus, topics.TRIAL_STATUS, self._on_status, topics.CONTROL
        )
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self._stop = False
        self._seen: set[int] = set()
        self.wall0 = time.monotonic()
        self.thread = threading.Thread(target=self._spin, daemon=True)
        self.thread.start()

    def _spin(self):
        while not self._stop and self.context.ok():
            self.executor.spin_once(timeout_sec=0.1)

    def _on_goal(self, m: GoalDistance):
        ns = m.header.stamp.sec * 10**9 + m.header.stamp.nanosec
        if ns in self._seen:  # re-sent while the simulator waited
            return
        self._seen.add(ns)
        if not self._seen or self.readings == 0:
            self.wall0 = time.monotonic()  # RTF counts from the first reading
        self.sim_time_s = ns * 1e-9
        self.distance_m = m.distance_m
        self.min_distance_m = min(self.min_distance_m, m.distance_m)
        self.sum_distance += m.distance_m
        self.readings += 1

    def _on_rotor(self, m: RotorState):
        self.omega_rad_s = m.commanded_omega_rad_s

    def _on_status(self, m: TrialStatus):
        self.status = m

    def line(self) -> str:
        wall = time.monotonic() - self.wall0
        rtf = self.sim_time_s / wall if wall > 0 else 0.0
        return (
            f"t = {self.sim_time_s:7.2f} s  d = {self.distance_m:5.3f} m  "
            f"omega = {self.omega_rad_s:6.2f} rad/s  RTF {rtf:4.1f}"
        )

    def close(self):
        self._stop = True
        self.thread.join(timeout=2.0)
        self.executor.shutdown()
        self.node.destroy_node()
        rclpy.try_shutdown(context=self.context)
