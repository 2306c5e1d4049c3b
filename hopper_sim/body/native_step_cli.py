"""The native physics step's build command (``body.native_step``): parses and calls.

Built by ``make setup`` against the installed pybullet (its plugin headers from pybullet's
own source distribution on PyPI, the same version):

    python -m hopper_sim.body.native_step_cli build [--force]   # build into the venv
    python -m hopper_sim.body.native_step_cli where             # print the library's path
"""

from __future__ import annotations

import sys
from pathlib import Path

from hopper_sim.body.native_step import COMPILER, build, library_path
from hopper_sim.common.native_lib import build_command, run_build_command


def main(argv: list[str] | None = None) -> int:
    ap, build_verb = build_command(
        "python -m hopper_sim.body.native_step_cli", __doc__, "the plugin"
    )
    build_verb.add_argument("--work", type=Path, default=Path("build/native_step"),
                            help="where pybullet's source distribution is kept")  # fmt: skip
    args = ap.parse_args(argv)
    return run_build_command(
        args, "native step", COMPILER, library_path, lambda a: build(a.work, a.force)
    )


if __name__ == "__main__":
    sys.exit(main())
