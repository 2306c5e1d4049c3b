"""Characterization of the body (paper Sec. 3.2, Figs. 4-6) with the physics core alone:
constant omega per run, 10 s; Eqs. 10-11 over t = 5..10 s in 1 s intervals; FFT of the
tip over the same window. ``python -m hopper_sim.experiments.characterize --out DIR``."""

from __future__ import annotations

import sys
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

from hopper_sim.analysis.characterization import characterization_row, parse_omegas, write_csv
from hopper_sim.analysis.figures import fig_characterization
from hopper_sim.body.robot_params import RobotParams, load_robot_params
from hopper_sim.body.simulator import HopperSimulator
from hopper_sim.common.cli import OneLineParser
from hopper_sim.common.contract import ExitCode, Phase
from hopper_sim.common.param_spec import ParameterError
from hopper_sim.nodes.sim_params import sim_config


def run_constant(
    params: RobotParams,
    omega: float,
    duration_s: float = 10.0,
    physics_dt_s: float = 1 / 2000,
    rotor_start_angle_rad: float = 0.0,
    physics_step: str | None = None,
) -> dict:
    """A constant-omega run on the physics core alone (no graph): ``omega`` rad/s for
    ``duration_s`` s after the settle, physics step ``physics_dt_s`` s computed by
    ``physics_step`` (native | python; None: the sim node's YAML, native)."""
    # no body states or markers: nothing here reads them (the same trajectory, ~8 % less
    # time than sampling them at the node's rates)
    step = {} if physics_step is None else {"physics_step": physics_step}
    cfg = sim_config(
        physics_dt_s=physics_dt_s,
        duration_s=duration_s,
        state_rate_hz=0.0,
        marker_rate_hz=0.0,
        **step,
    )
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
    with ProcessPoolExecutor(jobs) as ex:
        futures = [ex.submit(run_constant, params, float(w), duration_s) for w in omegas]
        return [f.result() for f in futures]


PROG = "hopper-characterize"


def main(argv=None) -> int:
    ap = OneLineParser(prog=PROG, description=__doc__)
    ap.add_argument("--omegas", default="0:60:2.5")
    ap.add_argument("--duration", type=float, default=10.0)
    ap.add_argument("--model", default=None, help="robot YAML (default config/robot.yaml)")
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--out", type=Path, required=True)
    args = ap.parse_args(argv)
    try:
        params, omegas = load_robot_params(args.model), parse_omegas(args.omegas)
        if args.duration < 10.0 or args.jobs < 1:
            raise ParameterError("--duration must be >= 10 s (statistics over 5-10 s), --jobs >= 1")
    except ParameterError as e:
        print(f"{PROG}: {e}", file=sys.stderr)
        return ExitCode.USAGE
    args.out.mkdir(parents=True, exist_ok=True)
    rows = sweep(params, omegas, args.duration, args.jobs)
    write_csv(rows, args.out / "characterization.csv")
    fig_characterization(rows, args.out)
    print(f"wrote {args.out / 'characterization.csv'} and Figs. 4-6")
    return ExitCode.OK


if __name__ == "__main__":
    raise SystemExit(main())
