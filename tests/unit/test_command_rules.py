"""The sim node's command rules without ROS: lockstep takes only the current step's
answer, real time holds the newest valid command, the watchdog stops and resumes."""

from __future__ import annotations

import math

import numpy as np
import pytest

from hopper_sim.body.command_filter import CommandFilter
from hopper_sim.body.command_rules import Mode, Stepper, Watchdog
from hopper_sim.body.robot_params import load_robot_params
from hopper_sim.body.simulator import HopperSimulator
from hopper_sim.nodes.sim_params import sim_config


@pytest.fixture(scope="module")
def sim():
    s = HopperSimulator(
        load_robot_params(), sim_config(duration_s=1.0, gravity_ramp_s=0.2, settle_s=0.1)
    )
    yield s
    s.close()


def stepper(sim, mode, timeout_s=0.5):
    return Stepper(sim, CommandFilter(0.0, 100.0, log=lambda _m: None), mode, timeout_s)


def test_lockstep_applies_only_the_answer_to_the_current_reading(sim):
    st = stepper(sim, Mode.LOCKSTEP)
    now = sim.stamp_ns()
    assert not st.offer(30.0, now - 50_000_000, 0.0)  # the previous step's answer
    assert not st.offer(30.0, now + 50_000_000, 0.0)  # a future step's
    assert not st.offer(math.nan, now, 0.0) and not st.offer(150.0, now, 0.0)
    assert not st.ready
    with pytest.raises(RuntimeError, match="no command"):
        st.advance_lockstep()
    assert st.offer(31.0, now, 0.0) and st.ready
    samples = st.advance_lockstep()
    assert sim.omega_rad_s == 31.0 and len(samples) == 5  # 100 Hz over one 0.05 s period
    assert sim.stamp_ns() == now + 50_000_000 and not st.ready  # used once
    assert st.filter.applied == 1
    assert st.filter.rejected == {"non_finite": 1, "out_of_range": 1, "stale": 2, "foreign": 0}


def test_realtime_holds_the_newest_command_and_the_watchdog_stops_and_resumes(sim):
    st = stepper(sim, Mode.REALTIME, timeout_s=0.5)
    st.start_realtime(100.0)
    assert st.realtime_command(100.1) == (0.0, Watchdog.QUIET)  # none yet, not timed out
    assert st.offer(40.0, 2_000, 100.2)
    assert not st.offer(20.0, 1_000, 100.3)  # older than the newest applied: stale
    assert st.realtime_command(100.4) == (40.0, Watchdog.QUIET)
    assert st.realtime_command(100.71) == (0.0, Watchdog.TIMED_OUT)  # 0.51 s without one
    assert st.realtime_command(100.9) == (0.0, Watchdog.QUIET)  # still stopped, said once
    assert st.offer(35.0, 3_000, 101.0)
    assert st.realtime_command(101.1) == (35.0, Watchdog.RESUMED)


def test_wall_time_report_sums_and_percentiles():
    from hopper_sim.body.command_rules import WallTime

    w = WallTime(physics_s=1.5, publish_s=0.25, wait_s=0.5, round_trips_s=[0.001] * 99 + [0.01])
    r = w.report(sim_time_s=10.0, trial_wall_s=2.5)
    assert (r["physics_s"], r["publish_s"], r["wait_s"], r["trial_wall_s"]) == (1.5, 0.25, 0.5, 2.5)
    assert r["round_trip_median_ms"] == pytest.approx(1.0)
    assert 1.0 < r["round_trip_p99_ms"] <= 10.0


def test_only_the_graphs_controller_drives_the_rotor(sim):
    st = Stepper(
        sim, CommandFilter(0.0, 100.0, log=lambda _m: None), Mode.LOCKSTEP, 0.5, "hopper_asm"
    )
    now = sim.stamp_ns()
    assert not st.offer(99.0, now, 0.0, "stranger") and not st.ready
    assert st.offer(30.0, now, 0.0, "hopper_asm") and st.ready
    assert st.filter.rejected["foreign"] == 1 and st.filter.applied == 1


def test_with_no_controller_named_the_first_that_answers_is_pinned(sim):
    st = Stepper(sim, CommandFilter(0.0, 100.0, log=lambda _m: None), Mode.REALTIME, 0.5)
    assert not st.offer(500.0, 1, 0.0, "bad_one")  # rejected: not pinned by it
    assert st.controller == "" and not st.pinned
    assert st.offer(30.0, 2, 0.0, "outside_controller") and st.pinned
    assert st.controller == "outside_controller"
    assert not st.offer(99.0, 3, 0.1, "stranger")
    assert st.realtime_command(0.2) == (30.0, Watchdog.QUIET)
    assert st.filter.rejected["foreign"] == 1


def test_round_trips_keep_a_fixed_size_and_their_percentiles():
    """A million round trips take no more room than one; the percentiles stay within the
    bins' 0.25 % of numpy's exact ones."""
    from hopper_sim.body.command_rules import RoundTrips

    rng = np.random.default_rng(3)
    values = rng.lognormal(math.log(2e-3), 0.6, 200_000)
    r = RoundTrips()
    size = len(r.counts)
    for v in values:
        r.append(float(v))
    assert len(r.counts) == size and len(r) == len(values)
    for got, exact in zip(r.percentiles([50, 99]), np.percentile(values, [50, 99]), strict=True):
        assert got == pytest.approx(exact, rel=2.5e-3)
    r.append(0.0)  # outside the bins' range: counted at the ends
    r.append(1e9)
    assert sum(r.counts) == len(r) == len(values) + 2
