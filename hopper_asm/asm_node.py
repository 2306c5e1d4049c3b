"""ASM controller node: GoalDistance in (the distance, and the bearing for activity
'bearing', Sec. 5), RotorCommand and AsmState out (Eqs. 12-14)."""

from __future__ import annotations

import sys

from hopper_asm.asm import Asm, AsmConfig, InvalidReading
from hopper_asm.asm_params import ASM_SPECS
from hopper_asm.controller_node import ControllerNode, run
from hopper_interfaces_msgs.msg import AsmState
from hopper_sim.common import contract
from hopper_sim.ros import qos
from hopper_sim.ros.node_params import fail_parameter
from hopper_sim.wire.cdr import HEADER_FIELDS, packer

# The state as CDR bytes packed from its values (wire.cdr.packer): ~0.5 us against ~8 us
# for the message object and its packing, once a control period.
PACK_STATE = packer(AsmState, [
    *HEADER_FIELDS, "distance_m", "activity", "omega_rad_s", "noise_rad_s2", "drift_rad_s2",
    "sigma", "nearest_attractor", "attractors_rad_s",
])  # fmt: skip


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
        self.attractors = [float(a) for a in self.asm.potential.attractors]

    def decide(self, reading, dt_s):
        try:
            st = self.asm.step(reading.distance_m, dt_s, reading.bearing_rad)
        except InvalidReading as e:
            self.log.warning(f"ignored reading: {e}", throttle_duration_sec=1.0)
            return None
        stamp = reading.header.stamp
        self.pub_state.publish(
            PACK_STATE(
                stamp.sec, stamp.nanosec, "motor", float(reading.distance_m), st.activity,
                st.omega_rad_s, st.noise, st.drift, self.p["sigma"], st.basin, self.attractors,
            )
        )  # fmt: skip
        return min(max(st.omega_rad_s, self.p["command_min_rad_s"]), self.p["command_max_rad_s"])


def main() -> int:
    return run(AsmNode)


if __name__ == "__main__":
    sys.exit(main())
