"""Characterization of the body (paper Sec. 3.2, Figs. 4-6) with the physics core alone:
constant omega per run, 10 s; Eqs. 10-11 over t = 5..10 s in 1 s intervals; FFT of the
tip over the same window. ``python -m hopper_sim.science.characterize --out DIR``."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

from hopper_sim.analysis.characterization import WINDOW_S, characterization_row, write_csv
from hopper_sim.analysis.figures import fig_characterization
from hopper_sim.body.robot_params import RobotParams, load_robot_params
from hopper_sim.body.simulator import HopperSimulator
from hopper_sim.common.cli import OneLineParser, float_in, int_in, number_grid
from hopper_sim.common.contract import ExitCode, Phase
from hopper_sim.common.param_spec import ParameterError
from hopper_sim.launch.workers import interruptible, worker_pool
from hopper_sim.nodes.sim_params import SIM_SPECS, sim_config, sim_params


def run_constant(
    params: RobotParams,
    omega: float,
    duration_s: float = 10.0,
    physics_dt_s: float | None = None,
    rotor_start_angle_rad: float = 0.0,
    physics_step: str | None = None,
) -> dict:
    """A constant-omega run on the physics core alone (no graph): ``omega`` rad/s for
    ``duration_s`` s after the settle, physics step ``physics_dt_s`` s computed by
    ``physics_step`` (native | python; each None: the sim node's YAML)."""
    # no body states or markers: nothing here reads them (the same trajectory, ~8 % less
    # time than sampling them at the node's rates)
    given = {"physics_dt_s": physics_dt_s, "physics_step": physics_step}
    given = {k: v for k, v in given.items() if v is not None}
    cfg = sim_config(duration_s=duration_s, state_rate_hz=0.0, marker_rate_hz=0.0, **given)
    sim = HopperSimulator(params, cfg, rotor_start_angle_rad=rotor_start_angle_rad)
    try:
        xy, heading, times, tip_t, tips = [], [], [], [], []
        while True:
            r = sim.reading()
            xy.append(r.j_xyz[:2].copy())
            heading.append(r.heading_rad)
            times.append(r.time_s)
            if sim.phase is not Phase.RUNNING:
                break
            for s in sim.advance(omega):
                tip_t.append(s.time_s)
                tips.append(s.position)
        unstable = sim.phase is Phase.UNSTABLE
    finally:
        sim.close()
    row = characterization_row(omega, times, xy, heading, tip_t, tips, unstable)
    row["trajectory"] = np.array(xy)
    row["times_s"] = np.array(times)
    row["heading_rad"] = np.unwrap(np.array(heading))
    return row


def sweep(params: RobotParams, omegas, duration_s=10.0, jobs=2) -> list[dict]:
    with worker_pool(jobs) as ex:
        futures = [ex.submit(run_constant, params, float(w), duration_s) for w in omegas]
        return [f.result() for f in futures]


PROG = "hopper-characterize"
STATS_END_S = WINDOW_S[1]  # a run must reach the end of the statistics window (s)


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
    try:
        params = load_robot_params(args.model)
    except ParameterError as e:
        print(f"{PROG}: {e}", file=sys.stderr)
        return ExitCode.USAGE
    args.out.mkdir(parents=True, exist_ok=True)
    rows = sweep(params, args.omegas, args.duration, args.jobs)
    write_csv(rows, args.out / "characterization.csv")
    fig_characterization(rows, args.out)
    print(f"wrote {args.out / 'characterization.csv'} and Figs. 4-6")
    return ExitCode.OK


if __name__ == "__main__":
    raise SystemExit(main())
