"""Characterization of the body (paper Sec. 3.2, Figs. 4-6) with the physics core alone:
constant omega per run, 10 s; Eqs. 10-11 over t = 5..10 s in 1 s intervals; FFT of the
tip over the same window. ``python -m hopper_sim.characterize --out DIR``."""

from __future__ import annotations

import argparse
import csv
import math
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

from hopper_sim.metrics import dominant_amplitudes, motion_stats
from hopper_sim.robot_params import RobotParams, load_robot_params
from hopper_sim.simulator import PHASE_UNSTABLE, HopperSimulator, SimConfig

COLUMNS = [
    "omega_rad_s",
    "amp_x_m",
    "amp_y_m",
    "amp_z_m",
    "D_m_m",
    "sigma_D_m",
    "theta_m_rad",
    "sigma_theta_rad",
    "phi_m_rad",
    "sigma_phi_rad",
    "unstable",
]
WINDOW_S = (5.0, 10.0)  # Sec. 3.2: t_0 = 5 s, t_5 = 10 s
INTERVAL_S = 1.0


def characterization_row(omega: float, times, xy, heading, tip_times, tips, unstable: bool) -> dict:
    """One row of characterization.csv from a constant-omega run's samples: poses
    (times, xy, heading) at the control rate and tip positions (tip_times, tips). The
    physics-core sweep and the analysis of recorded runs both use this."""
    row = dict.fromkeys(COLUMNS, math.nan)
    row.update(omega_rad_s=float(omega), unstable=int(unstable))
    times, tip_times = np.asarray(times), np.asarray(tip_times)
    if unstable or len(times) == 0 or times[-1] < WINDOW_S[1] - 1e-6:
        return row
    xy, heading = np.asarray(xy), np.unwrap(np.asarray(heading))
    marks = np.arange(WINDOW_S[0], WINDOW_S[1] + 1e-9, INTERVAL_S)
    st = motion_stats(
        xy[[int(np.argmin(np.abs(times - t))) for t in marks]],
        heading[[int(np.argmin(np.abs(times - t))) for t in marks]],
    )
    window = (tip_times > WINDOW_S[0] + 1e-9) & (tip_times <= WINDOW_S[1] + 1e-9)
    amps, _ = dominant_amplitudes(np.asarray(tips)[window], float(np.median(np.diff(tip_times))))
    row.update(
        amp_x_m=amps[0],
        amp_y_m=amps[1],
        amp_z_m=amps[2],
        D_m_m=st.D_m,
        sigma_D_m=st.sigma_D,
        theta_m_rad=st.theta_m,
        sigma_theta_rad=st.sigma_theta,
        phi_m_rad=st.phi_m,
        sigma_phi_rad=st.sigma_phi,
    )
    return row


def run_constant(
    params: RobotParams,
    omega: float,
    duration_s: float = 10.0,
    physics_dt_s: float = 1 / 2000,
    rotor_start_angle_rad: float = 0.0,
) -> dict:
    """A constant-omega run on the physics core alone (no graph): ``omega`` rad/s for
    ``duration_s`` s after the settle, physics step ``physics_dt_s`` s."""
    cfg = SimConfig(physics_dt_s=physics_dt_s, duration_s=duration_s)
    sim = HopperSimulator(params, cfg, rotor_start_angle_rad=rotor_start_angle_rad)
    try:
        xy, heading, times, tip_t, tips = [], [], [], [], []
        while True:
            r = sim.reading()
            xy.append(r.j_xyz[:2].copy())
            heading.append(r.heading_rad)
            times.append(r.time_s)
            if sim.phase != "running":
                break
            for s in sim.advance(omega):
                tip_t.append(s.time_s)
                tips.append(s.position)
        unstable = sim.phase == PHASE_UNSTABLE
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


def write_csv(rows: list[dict], path: Path) -> None:
    with open(path, "w", newline="") as f:
        w = csv.DictWriter(f, COLUMNS, extrasaction="ignore")
        w.writeheader()
        for r in rows:
            w.writerow({k: (f"{r[k]:.6g}" if isinstance(r[k], float) else r[k]) for k in COLUMNS})


def parse_omegas(text: str) -> np.ndarray:
    """'a:b:step' (inclusive of b) or a comma list."""
    if ":" in text:
        a, b, s = (float(x) for x in text.split(":"))
        return np.round(np.arange(a, b + s / 2, s), 6)
    return np.array([float(x) for x in text.split(",")])


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--omegas", default="0:60:2.5")
    ap.add_argument("--duration", type=float, default=10.0)
    ap.add_argument("--model", default=None, help="robot YAML (default config/robot.yaml)")
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--out", type=Path, required=True)
    args = ap.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)
    rows = sweep(load_robot_params(args.model), parse_omegas(args.omegas), args.duration, args.jobs)
    write_csv(rows, args.out / "characterization.csv")
    from hopper_sim.analysis import fig_characterization

    fig_characterization(rows, args.out)
    print(f"wrote {args.out / 'characterization.csv'} and Figs. 4-6")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
