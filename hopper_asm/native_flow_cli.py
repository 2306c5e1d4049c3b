"""The ASM integrator's build command (``hopper_asm.native_flow``): parses and calls.

Built by ``make setup`` with the C compiler (``CC``, default ``cc``) into the venv:

    python -m hopper_asm.native_flow_cli build [--force]   # build into the venv
    python -m hopper_asm.native_flow_cli where             # print the library's path
"""

from __future__ import annotations

import sys

from hopper_asm.native_flow import COMPILER, build, library_path
from hopper_sim.common.native_lib import build_command, run_build_command


def main(argv: list[str] | None = None) -> int:
    ap, _ = build_command("python -m hopper_asm.native_flow_cli", __doc__, "the ASM integrator")
    args = ap.parse_args(argv)
    return run_build_command(
        args, "ASM integrator", COMPILER, library_path, lambda a: build(a.force)
    )


if __name__ == "__main__":
    sys.exit(main())
