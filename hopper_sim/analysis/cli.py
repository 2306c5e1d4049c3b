"""``hopper-analyze`` (``python -m hopper_sim.analysis.cli BAG_OR_DIR --out DIR``): the
command line of the offline analysis, ``analysis.campaign_analysis`` (what it writes is
that module's docstring); it parses and calls."""

from __future__ import annotations

import sys
from pathlib import Path

from hopper_sim.analysis.campaign_analysis import PROG, analyse, analyse_characterization
from hopper_sim.common.cli import OneLineParser, input_errors_in_one_line
from hopper_sim.common.contract import ExitCode
from hopper_sim.recording.bag_reader import BagError


def main(argv=None) -> int:
    ap = OneLineParser(prog=PROG, description="Analyse recorded trials from their bags alone.")
    ap.add_argument("bag", type=Path, help="a bag directory or .mcap, or a directory of bags")
    ap.add_argument("--out", type=Path, required=True, help="directory for the tables and figures")
    ap.add_argument("--no-figures", action="store_true", help="the tables only, no figures")
    ap.add_argument(
        "--characterization",
        action="store_true",
        help="constant-omega runs: characterization.csv and Figs. 4-6",
    )
    args = ap.parse_args(argv)
    return input_errors_in_one_line(PROG, lambda: run(args), (BagError,))


def run(args) -> int:
    """The analysis the parsed ``args`` ask for, its tables' paths printed."""
    if args.characterization:
        analyse_characterization(args.bag, args.out, not args.no_figures, progress=True)
        print(f"wrote {args.out / 'characterization.csv'}")
        return ExitCode.OK
    rows = analyse(args.bag, args.out, not args.no_figures, progress=True)
    for r in rows:
        print(
            f"{r['bag']}: mean {r['mean_distance_m']:.3f} m, min {r['min_distance_m']:.3f} m, "
            f"switches {r['switches']}, unstable {r['unstable']}"
        )
    print(f"wrote {args.out / 'summary.csv'}")
    return ExitCode.OK


if __name__ == "__main__":
    sys.exit(main())
