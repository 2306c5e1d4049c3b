"""ASM controller node: GoalDistance in, RotorCommand and AsmState out (Eqs. 12-14)."""

from __future__ import annotations

import sys

from hopper_asm.asm import Asm, AsmConfig, InvalidReading
from hopper_asm.asm_params import ASM_SPECS
from hopper_asm.controller_node import ControllerNode, run
from hopper_interfaces_msgs.msg import AsmState
from hopper_sim.common import contract, qos
from hopper_sim.common.node_params import fail_parameter
from hopper_sim.common.ros_time import stamp_ns
from hopper_sim.recording.cdr import AsmStateCdr


class AsmNode(ControllerNode):
    name = contract.ASM_NODE
    specs = ASM_SPECS

    def setup(self) -> None:
        try:
            self.asm = Asm(AsmConfig.from_params(self.p), rng=self.p["seed"])
        except ValueError as e:
            fail_parameter(self, str(e))
        # Transient local: a recorder whose subscription the ASM has not matched yet still
        # gets the first steps (seen: 3 of 20 lost in 50 cold starts when volatile).
        self.pub_state = self.create_publisher(AsmState, contract.ASM_STATE, qos.CONTROL)
        # as CDR bytes: only a recorder or a viewer reads it, and the message object (its
        # attractors array checked at each assignment) cost ~8 us a step to build
        self.state_cdr = AsmStateCdr("motor", [float(a) for a in self.asm.potential.attractors])

    def decide(self, reading, dt_s):
        try:
            st = self.asm.step(reading.distance_m, dt_s)
        except InvalidReading as e:
            self.log.warning(f"ignored reading: {e}", throttle_duration_sec=1.0)
            return None
        values = (
            float(reading.distance_m),
            st.activity,
            st.omega_rad_s,
            st.noise,
            st.drift,
            self.p["sigma"],
        )
        self.pub_state.publish(
            self.state_cdr.encode(stamp_ns(reading.header.stamp), values, st.basin)
        )
        return min(max(st.omega_rad_s, self.p["command_min_rad_s"]), self.p["command_max_rad_s"])


def main() -> int:
    return run(AsmNode)


if __name__ == "__main__":
    sys.exit(main())
