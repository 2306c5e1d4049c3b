"""Modes of the linearised body (foot welded): the vertical and fore-aft modes the gaits
come from, each checked against the nonlinear simulation started along it."""

from __future__ import annotations

import numpy as np
import pytest

from hopper_sim.analysis.modal import analyse, free_vibration, spectral_peak
from hopper_sim.body.robot_params import load_robot_params


@pytest.fixture(scope="module")
def body():
    params = load_robot_params()
    return params, analyse(params)


def test_the_first_vertical_mode_lies_below_the_slow_band_and_moves_the_motor_up(body):
    _params, a = body
    vertical = [m for m in a.modes if m.vertical_fraction > 0.8]
    assert vertical, [round(m.omega_rad_s, 1) for m in a.modes]
    assert 15.0 < vertical[0].omega_rad_s < 30.0
    assert a.residual < 1e-10 and a.min_clearance_m > 0.0  # it stands clear of the ground
    assert list(np.round([m.omega_rad_s for m in a.modes], 6)) == sorted(
        np.round([m.omega_rad_s for m in a.modes], 6)
    )


@pytest.mark.parametrize("mode", [1, 2])  # the vertical mode and the fore-aft one
def test_a_mode_matches_the_simulation_started_along_it(body, mode):
    params, a = body
    t, q, _Q, _X = free_vibration(params, a, mode, duration_s=2.0)
    w = spectral_peak(t, q)
    m = a.modes[mode]
    damped = m.omega_rad_s * np.sqrt(max(0.0, 1 - m.damping_ratio**2))
    assert w == pytest.approx(damped, rel=0.01)
