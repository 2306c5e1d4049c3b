"""The project's compiled parts: where they live and their build commands (no rclpy).

``make setup`` builds two small libraries into the venv, each beside the Python it stands
in for and giving the same bits: the native physics step (``body.native_step``, a PyBullet
plugin) and the ASM's integrator (``hopper_asm.native_flow``). Each has its command,
``python -m <module>_cli build [--force]`` and ``python -m <module>_cli where``.
"""

from __future__ import annotations

import os
import shutil
import sys
from collections.abc import Callable
from pathlib import Path

from hopper_sim.common.cli import OneLineParser
from hopper_sim.common.contract import ExitCode


def venv_library(name: str, env: str) -> Path:
    """``<venv>/lib/hopper/<name>``, or the path the environment variable ``env`` names."""
    return Path(os.environ.get(env) or Path(sys.prefix) / "lib" / "hopper" / name)


def build_command(prog: str, description: str, what: str) -> tuple[OneLineParser, object]:
    """The parser of a compiled part's command (``build [--force]``, ``where``) and its
    ``build`` verb's parser, for options of the part's own."""
    ap = OneLineParser(prog=prog, description=description)
    sub = ap.add_subparsers(dest="verb", required=True)
    build = sub.add_parser("build", help=f"build {what} into the venv")
    build.add_argument("--force", action="store_true", help="rebuild even if up to date")
    sub.add_parser("where", help=f"print {what}'s path")
    return ap, build


def run_build_command(
    args, what: str, compiler: tuple[str, str], library: Callable[[], Path], build
) -> int:
    """``where``: print ``library()``; ``build``: ``build(args)`` with the compiler the
    environment variable ``compiler[0]`` names (default ``compiler[1]``), 2 without one."""
    if args.verb == "where":
        print(library())
        return ExitCode.OK
    env, default = compiler
    if shutil.which(os.environ.get(env, default)) is None:
        print(f"{what}: no compiler '{os.environ.get(env, default)}' (set {env})", file=sys.stderr)
        return ExitCode.USAGE
    print(f"{what}: {build(args)}")
    return ExitCode.OK
