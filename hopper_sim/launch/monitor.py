"""Watch a running trial from outside the graph (for run_demo's progress line).

The running numbers use ``trial_metrics``, the definitions the recorder and the offline
analysis use.
"""

from __future__ import annotations

import time

from hopper_interfaces_msgs.msg import GoalDistance, RotorState, TrialStatus
from hopper_sim.analysis.trial_metrics import TrialMetrics
from hopper_sim.common import contract
from hopper_sim.common.ros_time import stamp_ns
from hopper_sim.ros import qos
from hopper_sim.ros.participant import Participant


class TrialMonitor(Participant):
    def __init__(self, domain_id: int):
        self.metrics = TrialMetrics()
        self.sim_time_s = 0.0
        self.omega_rad_s = float("nan")
        self.status: TrialStatus | None = None
        self.wall0 = time.monotonic()
        super().__init__(domain_id, contract.MONITOR_NODE)
        self.node.create_subscription(
            GoalDistance, contract.GOAL_DISTANCE, self._on_goal, qos.CONTROL
        )
        self.node.create_subscription(RotorState, contract.ROTOR_STATE, self._on_rotor, qos.STREAM)
        self.node.create_subscription(
            TrialStatus, contract.TRIAL_STATUS, self._on_status, qos.CONTROL
        )

    def _on_goal(self, m: GoalDistance):
        first = self.metrics.readings == 0
        if self.metrics.on_distance(stamp_ns(m.header.stamp), m.distance_m):
            if first:
                self.wall0 = time.monotonic()  # RTF counts from the first reading
            self.sim_time_s = stamp_ns(m.header.stamp) * 1e-9

    def _on_rotor(self, m: RotorState):
        self.omega_rad_s = m.commanded_omega_rad_s

    def _on_status(self, m: TrialStatus):
        self.status = m
        self.metrics.on_status(m.phase, stamp_ns(m.header.stamp))

    def line(self) -> str:
        if self.metrics.readings == 0:
            return "starting... (the graph is coming up; the first reading is t = 0)"
        wall = time.monotonic() - self.wall0
        rtf = self.sim_time_s / wall if wall > 0 else 0.0
        return (
            f"t = {self.sim_time_s:7.2f} s  d = {self.metrics.distance_m:5.3f} m  "
            f"omega = {self.omega_rad_s:6.2f} rad/s  RTF {rtf:4.1f}"
        )
