"""What every command line of the project shares (no rclpy)."""

from __future__ import annotations

import argparse
import sys

from hopper_sim.common.contract import ExitCode


class OneLineParser(argparse.ArgumentParser):
    """argparse, but a bad argument is one line on stderr and exit code 2 (no usage
    block): ``PROG: error: what was wrong (see PROG --help)``."""

    def error(self, message: str):
        print(f"{self.prog}: error: {one_line(message)} (see {self.prog} --help)", file=sys.stderr)
        raise SystemExit(ExitCode.USAGE)


def one_line(text: str) -> str:
    """``text`` with control characters (a newline in an argument...) shown escaped."""
    return "".join(c if c.isprintable() else repr(c)[1:-1] for c in text)
