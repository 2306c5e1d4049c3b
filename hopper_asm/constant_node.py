"""Constant controller: answers every reading with the same omega (characterization)."""

from __future__ import annotations

import sys

from hopper_asm.asm_params import CONSTANT_SPECS
from hopper_asm.controller_node import ControllerNode, run
from hopper_sim.common import contract


class ConstantNode(ControllerNode):
    name = contract.CONSTANT_NODE
    specs = CONSTANT_SPECS

    def decide(self, reading, dt_s):
        return self.p["omega_rad_s"]


def main() -> int:
    return run(ConstantNode)


if __name__ == "__main__":
    sys.exit(main())
