"""``python -m hopper_sim.science.steering --out DIR [--duration 60] [--grid NAME=A,B]``:
the gaits' heading rates over long runs (``science.heading_rates``, whose docstring says
what is fitted) into ``DIR/steering.csv``; it parses and calls."""

from __future__ import annotations

import sys
from pathlib import Path

from hopper_sim.body.robot_params import load_robot_params
from hopper_sim.common.cells import as_is, write_rows
from hopper_sim.common.cli import OneLineParser, float_in, grid_entry, int_in
from hopper_sim.common.contract import ExitCode
from hopper_sim.common.param_spec import ParameterError
from hopper_sim.launch.workers import interruptible
from hopper_sim.nodes.sim_params import SIM_SPECS
from hopper_sim.science import heading_rates
from hopper_sim.science.heading_rates import FIT_FROM_S, bodies

PROG = "python -m hopper_sim.science.steering"  # no console script of its own


def write_csv(rows: list[dict], path: Path) -> None:
    """The runs as ``steering.csv`` (``COLUMNS``), its directory made where missing."""
    path.parent.mkdir(parents=True, exist_ok=True)
    # the csv module's cells (a float's repr), not ``common.cells``' .6g: the tables in
    # results/ were written so
    write_rows(path, rows, heading_rates.COLUMNS, as_cell=as_is)


@interruptible(PROG)
def main(argv=None) -> int:
    ap = OneLineParser(prog=PROG, description=heading_rates.__doc__)
    ap.add_argument("--out", type=Path, required=True)
    longest = next(s for s in SIM_SPECS if s.name == "duration_s").hi
    ap.add_argument(
        "--duration",
        type=float_in(2 * FIT_FROM_S, longest, "s"),
        default=60.0,
        help="sim s per run",
    )
    ap.add_argument("--grid", type=grid_entry, action="append", default=[], metavar="NAME=V1,V2")
    ap.add_argument("--model", help="robot YAML (default config/robot.yaml)")
    ap.add_argument("--jobs", type=int_in(1), default=2)
    args = ap.parse_args(argv)
    try:
        base = load_robot_params(args.model)
        grid = dict(args.grid)
        bodies(base, grid)  # every grid value checked before anything runs
    except (ParameterError, ValueError, TypeError) as e:
        print(f"{PROG}: {e}", file=sys.stderr)
        return ExitCode.USAGE
    rows = heading_rates.run(base, grid, args.duration, args.jobs)
    write_csv(rows, args.out / "steering.csv")
    print(f"wrote {args.out / 'steering.csv'} ({len(rows)} runs)")
    return ExitCode.OK


if __name__ == "__main__":
    raise SystemExit(main())
