"""Eqs. 10-11 statistics and the tip FFT on signals with known answers."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from hopper_sim.analysis.motion import dominant_amplitudes, motion_stats
from hopper_sim.common.cli import parse_number_grid as parse_omegas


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


def test_trial_metrics_count_each_reading_once_whatever_the_order():
    """Readings re-sent while the simulator waits count once; a switch is counted at the
    control rate over the steps the simulator acted on; the answer to the final reading
    (after the trial ended) is not, even when it arrives before the end status."""
    from hopper_sim.analysis.trial_metrics import TrialMetrics
    from hopper_sim.common.contract import Phase

    ms = 50_000_000
    m = TrialMetrics()
    for k, d in enumerate([1.4, 1.3, 1.3, 1.2]):
        assert m.on_distance(k * ms, d)
        assert not m.on_distance(k * ms, d)  # re-sent: not counted again
    assert not m.on_distance(1 * ms, 1.3)  # an old one arriving late
    for k, basin in enumerate([0, 1, 1]):
        m.on_basin(k * ms, basin)
    m.on_basin(3 * ms, 0)  # the answer to the final reading ...
    m.on_status(int(Phase.RUNNING), 2 * ms)  # (a running status changes nothing)
    m.on_status(int(Phase.FINISHED), 3 * ms)  # ... the trial ended at that reading
    assert not m.on_distance(4 * ms, 1.0)  # after the end: ignored
    assert m.readings == 4 and m.switches == 1
    assert m.mean_distance_m == pytest.approx((1.4 + 1.3 + 1.3 + 1.2) / 4)
    assert m.min_distance_m == 1.2 and m.distance_m == 1.2 and not m.unstable
    assert m.min_distance_time_s == pytest.approx(0.15)  # the reading at 3 periods
    w = TrialMetrics()
    for k, d in enumerate([1.4, 1.1, 1.3, 1.1]):
        w.on_distance(k * ms, d)
    assert w.min_distance_time_s == pytest.approx(0.05)  # the first reading at the minimum
    u = TrialMetrics()
    u.on_distance(0, 1.4)
    u.on_status(int(Phase.UNSTABLE), 7 * ms)
    assert u.unstable and u.unstable_time_s == pytest.approx(0.35) == u.end_time_s


@settings(max_examples=300, deadline=None)
@given(
    basins=st.lists(st.integers(0, 2), max_size=40),
    order=st.randoms(use_true_random=False),
    end=st.none() | st.integers(0, 45),
)
def test_trial_metrics_switches_whatever_order_the_basins_arrive_in(basins, order, end):
    """The running count of switches equals the count over the basins in stamp order (up
    to the end's stamp), however they arrive: in order, shuffled, some sent again with
    another basin (the first one stands)."""
    from itertools import pairwise

    from hopper_sim.analysis.trial_metrics import TrialMetrics
    from hopper_sim.common.contract import Phase

    arrivals = list(enumerate(basins))
    order.shuffle(arrivals)
    arrivals += [(t, (b + 1) % 3) for t, b in arrivals[: len(arrivals) // 3]]  # the first counts
    m = TrialMetrics()
    if end is not None:
        m.on_status(int(Phase.FINISHED), end)
    for t, b in arrivals:
        m.on_basin(t, b)
    cut = [b for t, b in enumerate(basins) if end is None or t < end]
    assert m.switches == sum(1 for a, b in pairwise(cut) if a != b)


@settings(max_examples=100, deadline=None)
@given(
    basins=st.lists(st.integers(0, 2), min_size=1, max_size=400),
    order=st.randoms(use_true_random=False),
    end=st.none() | st.integers(0, 400),
)
def test_trial_metrics_keep_a_bounded_window_and_count_every_switch(basins, order, end):
    """A long trial through a small window (8): the kept basins stay within two windows,
    and the count over the folded ones and the window equals the count over them all,
    with arrivals shuffled within blocks of 4 and some sent again (the first stands)."""
    from itertools import pairwise

    from hopper_sim.analysis import trial_metrics
    from hopper_sim.analysis.trial_metrics import TrialMetrics
    from hopper_sim.common.contract import Phase

    window = 8
    arrivals = []
    for start in range(0, len(basins), 4):
        block = [(t, basins[t]) for t in range(start, min(start + 4, len(basins)))]
        order.shuffle(block)
        arrivals += block + [(t, (b + 1) % 3) for t, b in block[:1]]
    m = TrialMetrics()
    original, trial_metrics.BASIN_WINDOW = trial_metrics.BASIN_WINDOW, window
    try:
        for t, b in arrivals:
            m.on_basin(t, b)
            assert len(m._times) == len(m._seq) == len(m._prefix) <= 2 * window
        if end is not None:
            m.on_status(int(Phase.FINISHED), len(basins) - 1 - end % window)
    finally:
        trial_metrics.BASIN_WINDOW = original
    cut = [b for t, b in enumerate(basins) if m.end_ns is None or t < m.end_ns]
    assert m.switches == sum(1 for a, b in pairwise(cut) if a != b)
