"""Eqs. 10-11 statistics and the tip FFT on signals with known answers."""

import math

import numpy as np
import pytest

from hopper_sim.analysis.motion import dominant_amplitudes, motion_stats
from hopper_sim.experiments.characterize import parse_omegas


def test_straight_line_motion_stats():
    t = np.arange(6.0)
    xy = np.stack([0.01 * t * math.cos(0.3), 0.01 * t * math.sin(0.3)], axis=1)
    st = motion_stats(xy, np.full(6, 0.3))
    assert st.D_m == pytest.approx(0.01)
    assert st.theta_m == pytest.approx(0.3) and st.sigma_theta == pytest.approx(0, abs=1e-12)
    assert st.phi_m == pytest.approx(0.3) and st.sigma_D == pytest.approx(0, abs=1e-12)


def test_turning_in_place_has_no_net_displacement_and_spread_heading():
    ang = np.linspace(0, 2 * np.pi, 6)
    xy = 0.01 * np.stack([np.cos(ang), np.sin(ang)], axis=1)
    st = motion_stats(xy, ang)
    assert st.D_m < 1e-12 and st.sigma_theta > 1.0 and st.sigma_phi > 1.0


def test_dominant_amplitude_of_a_sine():
    dt = 1 / 200
    t = np.arange(1000) * dt
    sig = np.stack([0.004 * np.sin(40 * t), 0.001 * np.sin(25 * t + 1), 0.0 * t + 3], axis=1)
    sig[:, 2] += 0.002 * np.sin(10 * t)
    amp, w = dominant_amplitudes(sig, dt)
    assert amp[0] == pytest.approx(0.004, rel=0.1) and w[0] == pytest.approx(40, abs=1.3)
    assert amp[1] == pytest.approx(0.001, rel=0.1) and w[1] == pytest.approx(25, abs=1.3)
    assert amp[2] == pytest.approx(0.002, rel=0.15) and w[2] == pytest.approx(10, abs=1.3)


def test_parse_omegas_inclusive_range():
    assert list(parse_omegas("0:60:2.5"))[-1] == 60.0 and len(parse_omegas("0:60:2.5")) == 25
    assert list(parse_omegas("10,27.5")) == [10.0, 27.5]
