"""Watch a running trial from outside the graph (for run_demo's progress line)."""

from __future__ import annotations

import time

from hopper_interfaces_msgs.msg import GoalDistance, RotorState, TrialStatus
from hopper_sim import topics
from hopper_sim.participant import Participant
from hopper_sim.ros_time import stamp_ns


class TrialMonitor(Participant):
    def __init__(self, domain_id: int):
        self.sim_time_s = 0.0
        self.distance_m = float("nan")
        self.omega_rad_s = float("nan")
        self.min_distance_m = float("inf")
        self.sum_distance, self.readings = 0.0, 0
        self.status: TrialStatus | None = None
        self._seen: set[int] = set()
        self.wall0 = time.monotonic()
        super().__init__(domain_id, "hopper_demo_monitor")
        self.node.create_subscription(
            GoalDistance, topics.GOAL_DISTANCE, self._on_goal, topics.CONTROL
        )
        self.node.create_subscription(RotorState, topics.ROTOR_STATE, self._on_rotor, topics.STREAM)
        self.node.create_subscription(
            TrialStatus, topics.TRIAL_STATUS, self._on_status, topics.CONTROL
        )

    def _on_goal(self, m: GoalDistance):
        ns = stamp_ns(m.header.stamp)
        if ns in self._seen:  # re-sent while the simulator waited
            return
        self._seen.add(ns)
        if self.readings == 0:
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
