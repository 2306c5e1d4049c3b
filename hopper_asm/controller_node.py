"""Common ROS plumbing of the controllers: answer each GoalDistance reading with a
RotorCommand carrying the reading's stamp (what the lockstep simulator waits for).

A reading already answered (the simulator re-sends while it waits) gets the same
command again; a reading older than the last one answered is ignored.
"""

from __future__ import annotations

from hopper_interfaces_msgs.msg import GoalDistance, RotorCommand
from hopper_sim.common import contract
from hopper_sim.common.param_spec import Spec
from hopper_sim.common.ros_time import stamp_ns
from hopper_sim.ros import qos
from hopper_sim.ros.intra_process import ComposableNode, IntraProcess
from hopper_sim.ros.node_main import run_node, spin
from hopper_sim.ros.node_params import node_parameters
from hopper_sim.wire.cdr import HEADER_FIELDS, packer

# The command as CDR bytes packed from its values (wire.cdr.packer): ~0.3 us against
# ~4 us for the message object and its packing, once a control period.
PACK_COMMAND = packer(RotorCommand, [*HEADER_FIELDS, "omega_rad_s", "controller"])


class ControllerNode(ComposableNode):
    """Subclasses set ``name``/``specs`` and implement ``decide(reading, dt) -> omega``."""

    name = "controller"
    specs: list[Spec] = []

    def __init__(self, intra: IntraProcess | None = None):
        super().__init__(self.name, intra=intra)
        self.log = self.get_logger()
        self.p = node_parameters(self, self.specs)
        self._name = self.get_name()
        self.setup()
        self.pub_cmd = self.create_publisher(RotorCommand, contract.ROTOR_COMMAND, qos.CONTROL)
        self.sub = self.create_subscription(
            GoalDistance, contract.GOAL_DISTANCE, self._on_reading, qos.CONTROL
        )
        self.last_ns: int | None = None
        self.last_cmd: bytes | None = None  # the last command sent, serialized

    def setup(self) -> None:
        pass

    def decide(self, reading: GoalDistance, dt_s: float | None) -> float:
        raise NotImplementedError

    def _on_reading(self, msg: GoalDistance) -> None:
        ns = stamp_ns(msg.header.stamp)
        if self.last_ns is not None and ns <= self.last_ns:
            if ns == self.last_ns and self.last_cmd is not None:
                self.pub_cmd.publish(self.last_cmd)  # the simulator asks again
            return
        dt = None if self.last_ns is None else (ns - self.last_ns) * 1e-9
        omega = self.decide(msg, dt)
        if omega is None:
            return
        stamp = msg.header.stamp
        cmd = PACK_COMMAND(stamp.sec, stamp.nanosec, "motor", float(omega), self._name)
        self.last_ns, self.last_cmd = ns, cmd
        self.pub_cmd.publish(cmd)


def run(node_cls) -> int:
    return run_node(node_cls.name, node_cls, spin, node_cls.destroy_node)
