"""Simulator node: the curved beam hopper in PyBullet behind ROS 2 topics.

Publishes /clock, the pose, tip and rotor state, the goal distance (the robot's only
sensor), trial status, the URDF and markers (``nodes.sim_messages``); takes RotorCommand.
The trial itself is ``body.simulator.HopperSimulator``; which command applies when
(lockstep or real time), the watchdog and the wall-time accounts are
``body.command_rules.Stepper``; the loop around them (the lockstep wait, the re-send and the
give-up, the hold for a lagging recorder, the real-time pacing, the finish) is
``body.trial_loop.TrialLoop``. This node only reads its parameters, waits for the graph,
wires the loop's ports to its publishers and executor, and spins.
"""

from __future__ import annotations

import sys
import time

import rclpy
import yaml
from rclpy.duration import Duration
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor

from hopper_interfaces_msgs.msg import RotorCommand, TrialMetrics
from hopper_sim.body.command_filter import CommandFilter
from hopper_sim.body.command_rules import Mode, Stepper
from hopper_sim.body.native_step import NativeStepUnavailable
from hopper_sim.body.robot_params import RobotParams, load_robot_params
from hopper_sim.body.simulator import HopperSimulator, SimConfig
from hopper_sim.body.trial_loop import ACK_BUDGET_S, TrialLoop, TrialPorts
from hopper_sim.common import contract
from hopper_sim.common.param_spec import ParameterError
from hopper_sim.common.ros_time import NS_PER_S
from hopper_sim.nodes.sim_messages import SimMessages
from hopper_sim.nodes.sim_params import SIM_SPECS
from hopper_sim.ros import graph_wait, qos
from hopper_sim.ros.intra_process import ComposableNode, IntraProcess
from hopper_sim.ros.node_main import run_node
from hopper_sim.ros.node_params import fail_parameter, node_parameters
from hopper_sim.wire.cdr import HEADER_FIELDS, reader

EXIT_TRIAL_FAILED = contract.ExitCode.TRIAL_FAILED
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
        robot = self._make_sim(p)
        command_filter = CommandFilter(
            p["omega_min_rad_s"], p["omega_max_rad_s"], log=self.get_logger().warning
        )
        self.stepper = Stepper(
            self.sim, command_filter, Mode(p["mode"]), p["command_timeout_s"], p["controller_node"]
        )
        self.out = SimMessages(self, self.sim, robot, command_filter)
        self.create_subscription(
            RotorCommand, contract.ROTOR_COMMAND, self._on_command, qos.CONTROL, raw=True
        )
        # The recorder's live metrics say how far it has taken the trial (backpressure).
        self.create_subscription(
            TrialMetrics, contract.TRIAL_METRICS, self._on_recorder, qos.STREAM, raw=True
        )
        self.out.publish_description(static_frames=bool(p["state_rate_hz"]))
        self.executor_ = SingleThreadedExecutor()
        self.executor_.add_node(self)
        self.intra = intra  # composed: messages to the other nodes wait in it until _deliver
        out = self.out
        ports = TrialPorts(
            out.reading, out.samples, out.status, out.resend_reading,
            self._spin, self._deliver, rclpy.ok, self.get_logger(),
        )  # fmt: skip
        self.loop = TrialLoop(
            self.stepper,
            ports,
            control_dt_s=p["control_dt_s"],
            real_time_factor=p["real_time_factor"],
            recorder_max_lag_s=p["recorder_max_lag_s"],
            serve_period_s=None if intra is None else SERVE_PERIOD_S,
        )

    def _make_sim(self, p: dict) -> RobotParams:
        """The trial's simulator (``self.sim``) from the parameters; returns the body."""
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
        return robot

    @property
    def filter(self) -> CommandFilter:
        return self.stepper.filter

    @property
    def failure(self) -> str:
        """Why the trial could not go on (Phase.FAILED), or ""."""
        return self.loop.failure

    @property
    def halt(self):
        """Composed: says why another node of the process stops the trial, or ""."""
        return self.loop.halt

    @halt.setter
    def halt(self, fn) -> None:
        self.loop.halt = fn

    def _deliver(self) -> None:
        """Composed: hand what was published to the other nodes now, as the middleware
        would while this node waits (so a reading's status never counts its own answer)."""
        if self.intra is not None:
            self.intra.flush()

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
        self.loop.on_recorder(sec * NS_PER_S + nsec)

    # ------------------------------------------------------------------ start-up
    def _graph_missing(self) -> str:
        """What the trial still waits for on the graph (``ros.graph_wait``), or ""."""
        return graph_wait.missing(
            self,
            lockstep=self.stepper.mode is Mode.LOCKSTEP,
            controller=self.p["controller_node"],
            readings_composed=self.composes(contract.GOAL_DISTANCE),
            wait_nodes=self.p["wait_for_nodes"],
            wait_topics=self.p["wait_for_topics"],
        )

    def wait_for_graph(self) -> None:
        deadline = time.monotonic() + self.p["startup_timeout_s"]
        last_log = 0.0
        while True:
            if not rclpy.ok():  # stopped by a signal while waiting: nothing to run
                raise ExternalShutdownException
            what = self._graph_missing()
            if not what:
                return
            if time.monotonic() > deadline:
                raise TimeoutError(
                    f"graph incomplete after {self.p['startup_timeout_s']} s: no {what}"
                )
            if time.monotonic() - last_log > 2.0:
                self.get_logger().info(f"waiting for {what}")
                last_log = time.monotonic()
            self._spin(0.05)

    # ------------------------------------------------------------------ the trial
    def run(self) -> int:
        self.wait_for_graph()
        # held for the recorder only if one publishes its progress (the live metrics)
        recorder = bool(self.count_publishers(contract.TRIAL_METRICS))
        self.get_logger().info(f"starting trial: mode {self.p['mode']}, {self.p['duration_s']:g} s")
        self.loop.run(hold_for_recorder=recorder)
        self._finish()
        return EXIT_TRIAL_FAILED if self.failure else contract.ExitCode.OK

    def _finish(self) -> None:
        report = self.loop.finish()
        if report is None:  # stopped by a signal: the context is gone, nothing to send
            return
        if self.p["timing_file"]:
            report["settle_wall_s"] = self.sim.settle_wall_s  # before t = 0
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
