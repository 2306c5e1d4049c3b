"""One row of the characterization (Sec. 3.2, Figs. 4-6) from a constant-omega run's
samples: Eqs. 10-11 over t = 5..10 s in 1 s intervals, the tip's FFT over the same window.
The physics-core sweep and the analysis of recorded runs both use it (no rclpy)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from hopper_sim.analysis.motion import dominant_amplitudes, motion_stats
from hopper_sim.common.cells import write_rows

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
    "heading_rate_rad_s",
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
    at = [int(np.argmin(np.abs(times - t))) for t in marks]
    st = motion_stats(xy[at], heading[at])
    # How fast the heading turns (signed, rad/s): a fast gait that turns walks an arc, and
    # the goal approach needs it straight over about a metre (docs/calibration.md).
    heading_rate = (heading[at[-1]] - heading[at[0]]) / (times[at[-1]] - times[at[0]])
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
        heading_rate_rad_s=float(heading_rate),
    )
    return row


def write_csv(rows: list[dict], path: Path) -> None:
    """The runs as ``characterization.csv`` (``COLUMNS``; a run's arrays left out)."""
    write_rows(path, [{k: r[k] for k in COLUMNS} for r in rows], COLUMNS)
