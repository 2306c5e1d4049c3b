"""Motion statistics of the paper (no rclpy): Eqs. 8-11 and the tip FFT of Fig. 4."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


def wrap(a):
    """Angle(s) wrapped to (-pi, pi]."""
    return np.angle(np.exp(1j * np.asarray(a)))


@dataclass
class MotionStats:
    D_m: float  # |mean displacement vector| per interval (m), Eq. 11
    sigma_D: float  # std of |q_i| (m)
    theta_m: float  # angle of the mean displacement (rad), Eq. 11
    sigma_theta: float  # std of theta_i about theta_m (rad)
    phi_m: float  # angle of the mean orientation vector (rad), Eq. 10
    sigma_phi: float  # std of phi_i about phi_m (rad)


def motion_stats(xy: np.ndarray, heading: np.ndarray) -> MotionStats:
    """From samples at t_0..t_n (positions n+1 x 2, headings n+1): p_i, q_i for i = 1..n."""
    q = np.diff(xy, axis=0)
    D = np.hypot(q[:, 0], q[:, 1])
    theta = np.arctan2(q[:, 1], q[:, 0])
    phi = np.asarray(heading)[1:]
    qm = q.mean(axis=0)
    pm = np.exp(1j * phi).mean()
    theta_m = math.atan2(qm[1], qm[0])
    phi_m = float(np.angle(pm))
    return MotionStats(
        D_m=float(np.hypot(*qm)),
        sigma_D=float(D.std()),
        theta_m=theta_m,
        sigma_theta=float(np.std(wrap(theta - theta_m))),
        phi_m=phi_m,
        sigma_phi=float(np.std(wrap(phi - phi_m))),
    )


def dominant_amplitudes(samples: np.ndarray, dt_s: float) -> tuple[np.ndarray, np.ndarray]:
    """Per column: the single-sided amplitude at the largest non-DC FFT peak, and its
    angular frequency (rad/s). ``samples`` is (n, k), evenly spaced by ``dt_s``."""
    x = samples - samples.mean(axis=0)
    n = len(x)
    spec = np.abs(np.fft.rfft(x * np.hanning(n)[:, None], axis=0)) * 2.0 / np.hanning(n).sum()
    w = np.fft.rfftfreq(n, dt_s) * 2 * np.pi
    idx = spec[1:].argmax(axis=0) + 1
    cols = np.arange(x.shape[1])
    return spec[idx, cols], w[idx]


def heading_rate_fit(times_s, heading_rad, from_s: float) -> float:
    """Long-run heading rate (rad/s): the slope of a line through the unwrapped heading
    over t >= ``from_s`` s (NaN with fewer than 10 samples there). Over 5 s a heading
    that turns a degree a second hides in a slow gait's wobble; over tens of seconds it
    is what decides whether a gait walks a line or an arc."""
    t, h = np.asarray(times_s), np.unwrap(np.asarray(heading_rad))
    keep = t >= from_s
    if keep.sum() < 10:
        return math.nan
    return float(np.polyfit(t[keep], h[keep], 1)[0])
