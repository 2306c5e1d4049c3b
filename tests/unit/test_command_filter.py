"""Rotor command validation: what is rejected, how it is counted, the stamp window."""

import math

from hopper_sim.body.command_filter import CommandFilter


def test_rejections_are_counted_by_kind_and_logged_once_per_period():
    logs = []
    f = CommandFilter(0.0, 100.0, log=logs.append, log_period_s=3600)
    assert f.accept(42.5, 50, 50, 50)
    for bad in (math.nan, math.inf, -math.inf):
        assert not f.accept(bad, 50, 50, 50)
    assert not f.accept(-1.0, 50, 50, 50) and not f.accept(100.5, 50, 50, 50)
    assert not f.accept(30.0, 0, 50, 50)  # older than the step (lockstep)
    assert not f.accept(30.0, 100, 50, 50)  # an answer to another step
    assert f.accept(30.0, 100, 50)  # real time: anything not older than min_ns
    assert f.applied == 2
    assert f.rejected == {"non_finite": 3, "out_of_range": 2, "stale": 2, "foreign": 0}
    assert len(logs) == 3 and all("rejected rotor command" in m for m in logs)
