"""``hopper-calibrate``: calibrate the body values the paper does not give against its
behaviour statements (Sec. 3.2), robustly, with CMA-ES (``run``; the statements:
``statements``; what it writes: ``run`` and ``report``).

    hopper-calibrate --out results/calibration --generations 15 --seed 1

Arguments: ``--reading`` one of the config's discrete readings; ``--generations`` CMA-ES
generations of ``optimizer.population`` candidates (0: score ``--start`` alone, every
probe run into ``probes.csv``); ``--seed`` the optimiser's seed (recorded in every row);
``--jobs`` worker processes.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import yaml

from hopper_sim.body.robot_params import load_robot_params
from hopper_sim.common.cli import OneLineParser, int_in
from hopper_sim.common.contract import ExitCode
from hopper_sim.common.param_spec import ParameterError
from hopper_sim.launch.workers import interruptible
from hopper_sim.science.calibration.report import report
from hopper_sim.science.calibration.run import Calibration, load_start
from hopper_sim.science.calibration.statements import load_config

PROG = "hopper-calibrate"


def parse_args(argv=None):
    ap = OneLineParser(
        prog=PROG,
        description="Calibrate the body against the paper's behaviour statements (CMA-ES).",
    )
    ap.add_argument("--config", type=Path, default=None, help="calibration YAML")
    ap.add_argument("--model", default=None, help="base robot YAML (default config/robot.yaml)")
    ap.add_argument("--reading", default="body_without_rotor", help="a reading of the config")
    ap.add_argument(
        "--generations",
        type=int_in(0),
        default=15,
        help="CMA-ES generations (0: score --start only)",
    )
    ap.add_argument("--start", type=Path, help="YAML of searched values to start from (best.yaml)")
    ap.add_argument("--seed", type=int, default=1, help="optimiser seed (default 1)")
    ap.add_argument("--jobs", type=int_in(1), default=2, help="worker processes (default 2)")
    ap.add_argument("--resume", action="store_true", help="go on from OUT/cma_state.pkl")
    ap.add_argument("--out", type=Path, required=True, help="output directory")
    return ap.parse_args(argv)


@interruptible(PROG)
def main(argv=None) -> int:
    args = parse_args(argv)
    try:
        cfg, base = load_config(args.config), load_robot_params(args.model)
        start = load_start(args.start) if args.start else None
        cal = Calibration(cfg, base, args.reading, args.out, args.seed, start)
        cal.open(args.resume)
    except (ParameterError, OSError, KeyError, yaml.YAMLError) as e:
        print(f"{PROG}: {e}", file=sys.stderr)
        return ExitCode.USAGE
    args.out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    bodies = cal.run(args.generations, args.jobs)
    report(cal, bodies, (time.perf_counter() - t0) / 60, args.jobs)
    return ExitCode.OK


if __name__ == "__main__":
    raise SystemExit(main())
