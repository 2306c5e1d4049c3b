"""``hopper-characterize`` (``python -m hopper_sim.science.characterize --out DIR``): the
body characterized on the physics core alone, Sec. 3.2's Figs. 4-6
(``science.constant_omega``); it parses and calls."""

from __future__ import annotations

from pathlib import Path

from hopper_sim.analysis.characterization import write_csv
from hopper_sim.analysis.figures import fig_characterization
from hopper_sim.body.robot_params import load_robot_params
from hopper_sim.common.cli import (
    OneLineParser,
    float_in,
    input_errors_in_one_line,
    int_in,
    number_grid,
)
from hopper_sim.common.contract import ExitCode
from hopper_sim.common.param_spec import ParameterError
from hopper_sim.launch.workers import interruptible
from hopper_sim.nodes.sim_params import SIM_SPECS, sim_params
from hopper_sim.science import constant_omega
from hopper_sim.science.constant_omega import STATS_END_S

PROG = "hopper-characterize"


def parse_args(argv=None):
    """The options, each checked before anything runs or is written."""
    sim = sim_params()
    duration = next(s for s in SIM_SPECS if s.name == "duration_s")
    omegas = number_grid(sim["omega_min_rad_s"], sim["omega_max_rad_s"])  # what it accepts
    ap = OneLineParser(prog=PROG, description=__doc__)
    ap.add_argument(
        "--omegas", type=omegas, default="0:60:2.5", help="rad/s: a:b:step or a,b,... "
        f"within the simulator's [{sim['omega_min_rad_s']:g}, {sim['omega_max_rad_s']:g}]",
    )  # fmt: skip
    ap.add_argument(
        "--duration", type=float_in(STATS_END_S, duration.hi, "s", "statistics over 5-10 s"),
        default=STATS_END_S, help="sim s per run",
    )  # fmt: skip
    ap.add_argument("--model", default=None, help="robot YAML (default config/robot.yaml)")
    ap.add_argument("--jobs", type=int_in(1), default=2, help="trials at a time")
    ap.add_argument("--out", type=Path, required=True, help="directory for the table and figures")
    return ap.parse_args(argv)


@interruptible(PROG)
def main(argv=None) -> int:
    args = parse_args(argv)
    return input_errors_in_one_line(PROG, lambda: run(args), (ParameterError,))


def run(args) -> int:
    """The constant-omega sweep the parsed ``args`` ask for: its table and Figs. 4-6."""
    params = load_robot_params(args.model)
    args.out.mkdir(parents=True, exist_ok=True)
    rows = constant_omega.sweep(params, args.omegas, args.duration, args.jobs)
    write_csv(rows, args.out / "characterization.csv")
    fig_characterization(rows, args.out)
    print(f"wrote {args.out / 'characterization.csv'} and Figs. 4-6")
    return ExitCode.OK


if __name__ == "__main__":
    raise SystemExit(main())
