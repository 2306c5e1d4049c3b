"""Characterization of the body (paper Sec. 3.2, Figs. 4-6) with the physics core alone:
constant omega per run, 10 s; Eqs. 10-11 over t = 5..10 s in 1 s intervals; FFT of the
tip over the same window. Its command line is
``science.characterize`` (``hopper-characterize``)."""

from __future__ import annotations

import numpy as np

from hopper_sim.analysis.characterization import WINDOW_S, characterization_row
from hopper_sim.body.robot_params import RobotParams
from hopper_sim.body.simulator import HopperSimulator
from hopper_sim.common.contract import Phase
from hopper_sim.launch.workers import worker_pool
from hopper_sim.nodes.sim_params import sim_config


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


STATS_END_S = WINDOW_S[1]  # a run must reach the end of the statistics window (s)


def sweep(params: RobotParams, omegas, duration_s=10.0, jobs=2) -> list[dict]:
    """``run_constant`` at each of ``omegas`` (rad/s), ``jobs`` worker processes."""
    with worker_pool(jobs) as ex:
        futures = [ex.submit(run_constant, params, float(w), duration_s) for w in omegas]
        return [f.result() for f in futures]
