"""``hopper-render``: a video of a recorded trial, or the robot's rest pose.

hopper-render BAG --out trial.mp4 [--speed 10] [--fps 25] [--start S] [--end S]
hopper-render --rest-pose --out robot.png [--model robot.yaml]
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from hopper_sim.common.cli import (
    OneLineParser,
    finite_float,
    float_in,
    input_errors_in_one_line,
    int_in,
)
from hopper_sim.common.contract import ExitCode
from hopper_sim.common.param_spec import ParameterError
from hopper_sim.recording.bag_reader import BagError, ReadReport

PROG = "hopper-render"


def parse_args(argv=None) -> argparse.Namespace:
    ap = OneLineParser(prog=PROG, description=__doc__)
    ap.add_argument("bag", nargs="?", type=Path, help="run directory or .mcap of a trial")
    ap.add_argument(
        "--out", type=Path, required=True, help=".mp4 or .gif (a bag); .png (rest pose)"
    )
    # 1e-3: 25,000 frames per sim second at 25 fps (6 million for a 250 s trial); far
    # below it the list of frame times alone would not fit in memory
    ap.add_argument(
        "--speed", type=float_in(1e-3, 1e4), default=10.0, help="sim seconds per video second"
    )
    ap.add_argument("--fps", type=int_in(1, 240), default=25, help="frames per video second")
    ap.add_argument(
        "--start", type=finite_float, help="first sim second (default: the trial's start)"
    )
    ap.add_argument("--end", type=finite_float, help="last sim second (default: the trial's end)")
    ap.add_argument("--width", type=int_in(64, 3840), default=640, help="3D view width (px)")
    ap.add_argument("--height", type=int_in(64, 2160), default=480, help="3D view height (px)")
    ap.add_argument("--rest-pose", action="store_true", help="the rest pose picture, no bag")
    ap.add_argument(
        "--model", help="--rest-pose: robot YAML (default: hopper_sim/config/robot.yaml)"
    )
    args = ap.parse_args(argv)
    if args.rest_pose == (args.bag is not None):
        ap.error("give a BAG to render, or --rest-pose (not both)")
    if args.start is not None and args.end is not None and args.end < args.start:
        ap.error(f"--end {args.end:g} lies before --start {args.start:g}")
    return args


def warn(report: ReadReport) -> None:
    """One line on stderr for a damaged or untrue metadata.yaml (the video is drawn from
    the MCAP files all the same: a tool that trusts that file would not see the bag so)."""
    if report.metadata:
        print(f"{PROG}: warning: {report.metadata_warning()}", file=sys.stderr)


def main(argv=None) -> int:
    args = parse_args(argv)
    if args.rest_pose:
        return input_errors_in_one_line(PROG, lambda: rest_pose(args), (ParameterError,))
    from hopper_sim.viewing.video import VideoError

    return input_errors_in_one_line(PROG, lambda: video(args), (VideoError, BagError))


def rest_pose(args) -> int:
    """The picture of the body ``args.model`` describes, at rest, into ``args.out``."""
    from hopper_sim.body.robot_params import load_robot_params
    from hopper_sim.viewing.render import render

    load_robot_params(args.model)  # its values checked before PyBullet starts
    render(args.model, args.out)
    print(f"wrote {args.out}")
    return ExitCode.OK


def video(args) -> int:
    """The video of the bag ``args.bag`` into ``args.out``."""
    from hopper_sim.viewing.video import VideoOptions, render_bag

    opts = VideoOptions(
        args.out, args.speed, args.fps, args.start, args.end, args.width, args.height
    )
    frames = render_bag(args.bag, opts, progress=True, on_read=warn)
    print(f"wrote {args.out} ({frames} frames)")
    return ExitCode.OK


if __name__ == "__main__":
    raise SystemExit(main())
