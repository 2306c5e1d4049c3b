"""``hopper-urdf``: the robot's URDF, as the simulator publishes it on
``/robot_description``, to a file or stdout (for RViz, Foxglove, ``check_urdf``,
``robot_state_publisher``).

hopper-urdf [--out FILE] [--model-file ROBOT.yaml]
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from hopper_sim.common.cli import OneLineParser, input_errors_in_one_line
from hopper_sim.common.contract import ExitCode
from hopper_sim.common.param_spec import ParameterError

PROG = "hopper-urdf"


def parse_args(argv=None) -> argparse.Namespace:
    ap = OneLineParser(
        prog=PROG,
        description=__doc__,
    )
    ap.add_argument("--out", type=Path, help="file to write (default: stdout)")
    ap.add_argument(
        "--model-file",
        "--model",
        dest="model_file",
        type=Path,
        metavar="ROBOT.yaml",
        help="the body's parameters, as the sim node's model_file (default: "
        "hopper_sim/config/robot.yaml)",
    )
    return ap.parse_args(argv)


def robot_urdf(model_file: Path | None = None) -> str:
    """The URDF of the body ``model_file`` describes (the simulator's, by default):
    ParameterError for a file that cannot be read or a value out of its range."""
    from hopper_sim.body.robot_description import urdf
    from hopper_sim.body.robot_params import load_robot_params

    return urdf(load_robot_params(model_file))


def main(argv=None) -> int:
    args = parse_args(argv)
    return input_errors_in_one_line(PROG, lambda: write_urdf(args), (ParameterError,))


def write_urdf(args) -> int:
    """The URDF of ``args.model_file`` to ``args.out`` (stdout without one)."""
    text = robot_urdf(args.model_file)
    if args.out is None:
        sys.stdout.write(text)
        return ExitCode.OK
    try:
        args.out.write_text(text)
    except OSError as e:
        raise ParameterError(f"cannot write {args.out}: {e.strerror}") from None
    print(f"wrote {args.out}", file=sys.stderr)
    return ExitCode.OK


if __name__ == "__main__":
    raise SystemExit(main())
