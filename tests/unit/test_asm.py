"""ASM core (no ROS): the potential, noise semantics, switching, determinism, bad input."""

from __future__ import annotations

import dataclasses
import math
import struct

import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st

from hopper_asm.asm import Asm, InvalidReading
from hopper_asm.asm_params import asm_config
from hopper_asm.potential import Potential
from hopper_sim.common.param_spec import ParameterError

D0 = math.sqrt(2.0)  # the start's distance to the goal (1, 1)
STEPS_250S = 5000  # 250 s at dt_c = 0.05 s


def run(sigma, steps=STEPS_250S, seed=1, d=D0, **kw):
    a = Asm(asm_config(sigma=sigma, **kw), rng=seed)
    return np.array([a.step(d).omega_rad_s for _ in range(steps)]), a


def test_potential_matches_eq13():
    p = Potential([27.5, 42.5])
    for w in (0.0, 27.5, 35.0, 42.5, 60.0):
        assert p.value(w) == pytest.approx((w - 27.5) ** 2 * (w - 42.5) ** 2)
        h = 1e-4
        assert p.gradient(w) == pytest.approx((p.value(w + h) - p.value(w - h)) / (2 * h), abs=1e-3)
    assert list(p.boundaries) == pytest.approx([35.0])
    assert [p.basin(w) for w in (20, 34.9, 35.1, 60)] == [0, 0, 1, 1]


def test_n_attractors():
    p = Potential([10.0, 25.0, 45.0])
    assert len(p.boundaries) == 2 and 10 < p.boundaries[0] < 25 < p.boundaries[1] < 45
    for attractors in ([10.0, 25.0, 45.0], [10.0, 27.5, 42.5]):
        q = Potential(attractors)
        for b in q.boundaries:  # maxima of U, not an attractor's root found a little off
            assert abs(q.gradient(b)) < 1e-6 * q.value(b) and q.curvature(b) < 0
        assert [q.basin(a) for a in attractors] == [0, 1, 2]
    w, _ = run(150.0, steps=200, attractors_rad_s=(10.0, 25.0, 45.0))
    assert np.all(np.isfinite(w))


def test_sigma_50_stays_in_its_well_for_250_s():
    p = Potential([27.5, 42.5])
    for initial in ("first", "second"):
        w, _ = run(50.0, initial=initial)
        basins = {p.basin(x) for x in w}
        assert basins == {0 if initial == "first" else 1}


def test_held_noise_switching_ladder_over_ten_seeds():
    """The numbers docs/paper.md states for eps's std = sigma (noise_gain 1), at
    d = sqrt(2) m over 250 s (ten seeds): sigma 50 and 100 never leave the first well, 150
    switches about once (measured: 0-2, 9 in all), 200 about 25 times (measured: 14-32).
    A noise drawn per substep, or scaled by sqrt(dt), lands far outside these."""
    p = Potential([27.5, 42.5])

    def switches(sigma, seed):
        w, _ = run(sigma, seed=seed, noise_gain=1.0)
        b = np.array([p.basin(x) for x in w])
        return int(np.sum(b[1:] != b[:-1]))

    s = {sigma: [switches(sigma, seed) for seed in range(10)] for sigma in (50, 100, 150, 200)}
    assert s[50] == [0] * 10 and s[100] == [0] * 10
    assert 3 <= sum(s[150]) <= 25 and max(s[150]) <= 5
    assert 15 <= np.median(s[200]) <= 40 and min(s[200]) >= 8


def test_time_near_each_attractor_matches_long_reference():
    """Two independent 250 s runs at sigma = 200 spend a share of time in the second
    basin close to a 10x longer reference run's."""
    p = Potential([27.5, 42.5])
    ref, _ = run(200.0, steps=10 * STEPS_250S, seed=11)
    share_ref = np.mean([p.basin(x) for x in ref])
    assert 0.2 < share_ref < 0.8  # the wells are symmetric: both are visited
    shares = [np.mean([p.basin(x) for x in run(200.0, seed=s)[0]]) for s in (21, 22, 23, 24)]
    assert abs(np.mean(shares) - share_ref) < 0.15


def test_same_seed_same_sequence_and_generator_injection():
    a, _ = run(150.0, steps=500, seed=5)
    b, _ = run(150.0, steps=500, seed=5)
    c, _ = run(150.0, steps=500, seed=6)
    assert np.array_equal(a, b) and not np.array_equal(a, c)
    g = np.random.default_rng(5)
    d = Asm(asm_config(sigma=150.0), rng=g)
    assert np.array_equal([d.step(D0).omega_rad_s for _ in range(500)], a)


@pytest.mark.parametrize("sigma", [50.0, 100.0, 150.0, 200.0])
@pytest.mark.parametrize("noise_model", ["held", "white"])
def test_integrator_bounded(sigma, noise_model):
    """Close to the goal (d = 0.05 m, A = 20) the well is steep: held noise stays within
    0.25 rad/s of the first attractor (measured <= 0.08); white noise, a jump of
    sigma * sqrt(dt) per step, stays within six of them of the attractors' span."""
    w, _ = run(sigma, steps=2000, noise_model=noise_model, d=0.05)
    assert np.all(np.isfinite(w))
    if noise_model == "held":
        assert np.max(np.abs(w - 27.5)) < 0.25
    else:
        jump = sigma * np.sqrt(0.05)
        assert 27.5 - 6 * jump < np.min(w) and np.max(w) < 42.5 + 6 * jump
        assert np.std(w) > 0.5 * jump  # the noise is really there


def test_white_noise_switches_more_than_held():
    p = Potential([27.5, 42.5])
    held, _ = run(100.0, steps=2000)
    white, _ = run(100.0, steps=2000, noise_model="white")
    sw = [int(np.sum(np.diff([p.basin(x) for x in w]) != 0)) for w in (held, white)]
    # at the start distance, sigma 100: held noise never leaves the well (README), white
    # noise crosses the barrier hundreds of times in 100 s (measured 846)
    assert sw[0] == 0 and sw[1] >= 200, sw


def test_initial_random_picks_an_attractor_from_the_seed():
    picks = {Asm(asm_config(initial="random"), rng=s).omega for s in range(20)}
    assert picks == {27.5, 42.5}


def test_progress_activity_rewards_approach():
    a = Asm(asm_config(sigma=0.0, activity="progress"), rng=0)
    a.step(1.0)
    approaching = [a.step(1.0 - 0.001 * i).activity for i in range(1, 60)][-1]
    b = Asm(asm_config(sigma=0.0, activity="progress"), rng=0)
    receding = [b.step(1.0 + 0.001 * i).activity for i in range(60)][-1]
    assert approaching > 5 * receding


def test_constant_activity_holds_the_start_k_over_d_whatever_is_sensed():
    """The control: A is the first reading's k / d, then blind to the distance."""
    a = Asm(asm_config(sigma=150.0, activity="constant", k=2.0), rng=5)
    held = [a.step(d).activity for d in (D0, 0.1, 5.0, 1e-6, 3.0)]
    assert held == [2.0 / D0] * 5
    fixed = Asm(asm_config(activity="constant", constant_a=0.25), rng=0)
    assert [fixed.step(d).activity for d in (D0, 0.2)] == [0.25, 0.25]


def test_constant_activity_at_the_start_value_is_the_feedback_at_a_fixed_distance():
    """Same seed, same A: the omega series are the same bits (the noise is the same draw)."""
    w_fb, _ = run(150.0, steps=2000, seed=3)
    w_ct, _ = run(150.0, steps=2000, seed=3, d=0.37, activity="constant", constant_a=1 / D0)
    assert np.array_equal(w_fb, w_ct)


def test_constant_activity_refuses_a_negative_value():
    with pytest.raises(ParameterError):
        asm_config(activity="constant", constant_a=-1.0)


# ---------------------------------------------------------------- activity 'bearing' (Sec. 5)
def bearing_asm(seed: int = 0, **kw) -> Asm:
    """An ASM on the bearing activity, its gaits travelling along +x unless ``kw`` says."""
    kw = {"sigma": 0.0, "activity": "bearing", "bearing_heading_offset_rad": [0.0], **kw}
    return Asm(asm_config(**kw), rng=seed)


def test_bearing_activity_rises_as_the_goal_comes_ahead():
    a = bearing_asm(k=2.0, bearing_a_min=0.1)
    betas = np.linspace(math.pi, 0.0, 37)  # from facing away to facing the goal
    left = [a.step(1.0, None, b).activity for b in betas]
    right = [a.step(1.0, None, -b).activity for b in betas]
    assert np.all(np.diff(left) > 0)
    assert left == right  # no side is preferred
    assert left[0] == pytest.approx(2.0 * 0.1, abs=1e-15)  # k * a_min facing away
    assert left[-1] == 2.0  # k facing the goal
    assert left[18] == pytest.approx(2.0 * (1 + 0.1) / 2)  # sideways: halfway


def test_bearing_activity_ignores_the_distance_and_turns_with_the_offset():
    a = bearing_asm()
    assert {a.step(d, None, 0.3).activity for d in (0.0, 0.05, 1.0, 40.0)} == {
        a.step(1.0, None, 0.3).activity
    }
    backwards = bearing_asm(bearing_heading_offset_rad=[math.pi])  # gaits going backwards
    assert backwards.step(1.0, None, math.pi).activity == 1.0  # goal behind = ahead
    assert backwards.step(1.0, None, 0.0).activity == pytest.approx(0.05, abs=1e-15)


def test_bearing_activity_keeps_omega_in_its_well_facing_the_goal_and_not_away():
    """What the activity is for: with eps's std 150 (noise_gain 1) the robot facing the
    goal holds its gait (A = k) and facing away it explores (A = k * a_min: the noise
    wins)."""
    facing = bearing_asm(3, sigma=150.0, noise_gain=1.0)
    away = bearing_asm(3, sigma=150.0, noise_gain=1.0)
    basins_facing = {facing.step(D0, None, 0.0).basin for _ in range(2000)}
    basins_away = {away.step(D0, None, math.pi).basin for _ in range(2000)}
    assert basins_facing == {0} and basins_away == {0, 1}


@settings(max_examples=300, deadline=None)
@given(
    bearing=st.floats(allow_nan=True, allow_infinity=True),
    a_min=st.floats(0.0, 1.0),
    k=st.floats(1e-9, 1e6),
    offset=st.floats(-math.pi, math.pi),
)
@example(bearing=math.pi, a_min=0.0, k=1.0, offset=0.0)
def test_property_the_bearing_activity_is_bounded_and_bad_bearings_refused(
    bearing, a_min, k, offset
):
    a = bearing_asm(k=k, bearing_a_min=a_min, bearing_heading_offset_rad=[offset])
    before = a.omega
    if not math.isfinite(bearing):
        with pytest.raises(InvalidReading, match="bearing"):
            a.step(1.0, None, bearing)
        assert a.omega == before
        return
    out = a.step(1.0, None, bearing)
    assert k * a_min * (1 - 1e-12) <= out.activity <= k * (1 + 1e-12)
    assert math.isfinite(out.omega_rad_s)


def test_bearing_activity_needs_a_bearing_the_others_do_not():
    with pytest.raises(InvalidReading, match="bearing None"):
        bearing_asm().step(1.0)
    with pytest.raises(InvalidReading, match="bearing"):
        bearing_asm().step(1.0, None, True)  # a bool is not a reading
    for activity in ("k_over_d", "progress"):
        a, b = (Asm(asm_config(sigma=150.0, activity=activity), rng=4) for _ in range(2))
        assert a.step(1.0).omega_rad_s == b.step(1.0, None, float("nan")).omega_rad_s


@pytest.mark.parametrize(
    "name, value",
    [("bearing_a_min", -0.01), ("bearing_a_min", 1.01), ("bearing_a_min", float("nan")),
     ("bearing_heading_offset_rad", [3.2]), ("bearing_heading_offset_rad", [0.0, -3.2]),
     ("bearing_heading_offset_rad", 0.5), ("bearing_heading_offset_rad", []),
     ("activity", "bearings")],
)  # fmt: skip
def test_bearing_parameters_are_validated(name, value):
    with pytest.raises(ParameterError, match=f"parameter '{name}' = .*: must be"):
        asm_config(**{"activity": "bearing", name: value})


def test_bearing_parameters_take_their_whole_ranges():
    for a_min, offset in ((0.0, -math.pi), (1.0, math.pi)):
        cfg = asm_config(activity="bearing", bearing_a_min=a_min,
                         bearing_heading_offset_rad=[offset, -offset])  # fmt: skip
        assert (cfg.bearing_a_min, cfg.bearing_heading_offset_rad) == (a_min, (offset, -offset))
    constant = Asm(asm_config(activity="bearing", bearing_a_min=1.0, sigma=0.0))
    assert {constant.step(1.0, None, b).activity for b in (0.0, 1.0, math.pi)} == {1.0}


def test_bearing_activity_reads_the_direction_of_the_gait_omega_is_in():
    """One offset per attractor: in the first well the first gait's direction counts,
    in the second the second's; one value serves both; any other count is refused."""
    offsets = [-0.85, 2.55]
    slow = bearing_asm(bearing_heading_offset_rad=offsets)
    fast = bearing_asm(bearing_heading_offset_rad=offsets, initial="second")
    assert slow.step(1.0, None, -0.85).activity == 1.0  # the slow gait heads at the goal
    assert fast.step(1.0, None, 2.55).activity == 1.0  # the fast gait heads at the goal
    assert fast.step(1.0, None, -0.85).activity < 0.1  # ... and away from it here
    both = [bearing_asm(bearing_heading_offset_rad=[2.55], initial=i) for i in ("first", "second")]
    assert {a.step(1.0, None, 2.55).activity for a in both} == {1.0}
    cfg = dataclasses.replace(asm_config(activity="bearing"), bearing_heading_offset_rad=(0, 1, 2))
    with pytest.raises(ValueError, match="1 or 2 values"):
        Asm(cfg)


def test_the_core_refuses_a_floor_out_of_range_given_without_the_specs():
    cfg = dataclasses.replace(asm_config(activity="bearing"), bearing_a_min=2.0)
    with pytest.raises(ValueError, match="bearing_a_min"):
        Asm(cfg)


@pytest.mark.parametrize("bad", [-1.0, float("nan"), float("inf"), -float("inf")])
def test_bad_reading_rejected_state_kept(bad):
    a = Asm(asm_config(sigma=150.0), rng=0)
    before = a.omega
    with pytest.raises(InvalidReading, match="goal distance"):
        a.step(bad)
    assert a.omega == before


@settings(max_examples=300, deadline=None)
@given(
    d=st.one_of(
        st.floats(allow_nan=True, allow_infinity=True),
        st.just(0.0),
        st.floats(min_value=1e300, max_value=1.7e308),
    ),
    sigma=st.sampled_from([50.0, 100.0, 150.0, 200.0]),
)
def test_property_any_distance_never_gives_non_finite_omega(d, sigma):
    a = Asm(asm_config(sigma=sigma), rng=1)
    try:
        out = a.step(d)
    except InvalidReading as e:
        assert "goal distance" in str(e)
        assert not (math.isfinite(d) and d >= 0)
    else:
        assert math.isfinite(d) and d >= 0
        assert math.isfinite(out.omega_rad_s) and math.isfinite(out.activity)
    assert math.isfinite(a.omega)


# ---------------------------------------------------------------- attractor placement
def _row(w, d_m, sigma_theta, unstable=0):
    return {"omega_rad_s": w, "D_m_m": d_m, "sigma_theta_rad": sigma_theta, "unstable": unstable}


def test_placement_puts_one_attractor_per_primitive_band():
    from hopper_asm.attractor_placement import attractors_from_bands, bands

    rows = [_row(w, 0.0001, 1.0) for w in (0, 5, 10)]
    rows += [_row(w, 0.002, 1.0) for w in (20, 22.5, 25, 27.5, 30)]
    rows[5] = _row(25, 0.012, 0.1)  # one noisy probe inside the slow band
    rows += [_row(w, 0.01, 0.1) for w in (35, 40, 45)]
    rows += [_row(w, 0.01, 0.1, 1) for w in (50, 55)]
    found = bands(rows)
    assert [(b.kind, b.lo_rad_s, b.hi_rad_s) for b in found] == [
        ("still", 0, 10),
        ("slow", 20, 30),
        ("fast", 35, 45),
        ("unstable", 50, 55),
    ]
    assert found[2].mean_speed_m_s == pytest.approx(0.01)
    assert attractors_from_bands(found) == [25.0, 40.0]


def test_placement_sees_one_kind_of_motion_when_speeds_are_alike():
    from hopper_asm.attractor_placement import attractors_from_bands, bands

    rows = [_row(w, 0.004 + 0.0001 * w, 1.0) for w in (20, 25, 30, 35, 40)]
    found = bands(rows)
    assert [b.kind for b in found] == ["moving"]
    with pytest.raises(ValueError, match="fewer than two"):
        attractors_from_bands(found)


def test_placement_ignores_bands_above_instability_and_refuses_one_band():
    from hopper_asm.attractor_placement import PlacementError, attractors_from_bands, bands

    rows = [_row(w, 0.002, 1.0) for w in (20, 25)] + [_row(30, 0.01, 0.1, 1)]
    rows += [_row(w, 0.01, 0.1) for w in (35, 40)]  # straight, but beyond an unstable omega
    with pytest.raises(PlacementError, match="fewer than two"):
        attractors_from_bands(bands(rows))


def _reference_integrate(potential, w, a, eps, dt):
    """The integrator's loop as it reads with the potential's functions and min()
    (``asm.midpoint_flow`` generates it with them written out)."""
    from hopper_asm.asm import MAX_MOVE_RAD_S, MAX_SUBSTEPS, STIFF_RELAX

    grad, curv = potential.gradient, potential.curvature
    t = 0.0
    for _ in range(MAX_SUBSTEPS):
        if t >= dt:
            return w, False
        stiffness = a * abs(curv(w)) + 1e-12
        if stiffness * (dt - t) > STIFF_RELAX:
            return w, True
        f = -grad(w) * a + eps
        h = min(dt - t, 0.25 / stiffness, MAX_MOVE_RAD_S / (abs(f) + 1e-12))
        mid = w + 0.5 * h * f
        w = w + h * (-grad(mid) * a + eps)
        t += h
    raise AssertionError("did not finish")


def _bits(result) -> tuple:
    w, stiff = result
    return struct.pack("<d", w), stiff


def _flow_cases(test):
    """An integrator's cases: any potential of one to four attractors, omega, activity,
    held noise and period, and two that take each of its branches."""
    test = given(
        attractors=st.lists(st.floats(0.0, 80.0), min_size=1, max_size=4, unique=True).filter(
            lambda a: min((abs(x - y) for x in a for y in a if x != y), default=1.0) > 0.5
        ),
        w=st.floats(-20.0, 100.0),
        a=st.floats(0.0, 40.0),
        eps=st.floats(-400.0, 400.0),
        dt=st.floats(1e-3, 0.2),
    )(test)
    test = example(attractors=[27.5, 42.5], w=30.0, a=5.0, eps=-80.0, dt=0.05)(test)  # stiff
    test = example(attractors=[27.5, 42.5], w=27.5, a=0.7, eps=150.0, dt=0.05)(test)  # steps
    return settings(max_examples=300, deadline=None)(test)


@_flow_cases
def test_the_generated_integrator_is_the_loop_bit_for_bit(attractors, w, a, eps, dt):
    from hopper_asm.asm import midpoint_flow

    potential = Potential(attractors)
    got = midpoint_flow(potential)(w, a, eps, dt)
    assert _bits(got) == _bits(_reference_integrate(potential, w, a, eps, dt))


def test_the_examples_take_both_branches_and_the_guard_stops_a_runaway(monkeypatch):
    from hopper_asm import asm

    flow = asm.midpoint_flow(Potential([27.5, 42.5]))
    assert flow(27.5, 0.7, 150.0, 0.05)[1] is False
    assert flow(30.0, 5.0, -80.0, 0.05)[1] is True
    monkeypatch.setattr(asm, "MAX_SUBSTEPS", 3)
    with pytest.raises(RuntimeError, match="did not finish"):
        asm.midpoint_flow(Potential([27.5, 42.5]))(27.5, 0.7, 150.0, 0.05)


def _native(potential, **kw):
    from hopper_asm.asm import native_midpoint_flow
    from hopper_asm.native_flow import library_path

    fn = native_midpoint_flow(potential, **kw)
    assert fn is not None, f"the ASM's native integrator is not built ({library_path()})"
    return fn


@_flow_cases
def test_the_native_integrator_is_the_generated_one_bit_for_bit(attractors, w, a, eps, dt):
    from hopper_asm.asm import midpoint_flow

    potential = Potential(attractors)
    got = _native(potential)(w, a, eps, dt)
    assert _bits(got) == _bits(midpoint_flow(potential)(w, a, eps, dt))


def test_the_native_integrator_takes_both_branches_and_its_guard_stops_a_runaway():
    flow = _native(Potential([27.5, 42.5]))
    assert flow(27.5, 0.7, 150.0, 0.05)[1] is False
    assert flow(30.0, 5.0, -80.0, 0.05)[1] is True
    with pytest.raises(RuntimeError, match="did not finish"):
        _native(Potential([27.5, 42.5]), max_substeps=3)(27.5, 0.7, 150.0, 0.05)


def test_the_asm_integrates_natively_where_built_and_in_python_otherwise(monkeypatch, tmp_path):
    """The same omegas over a trial's worth of readings either way."""
    from hopper_asm import asm as asm_mod
    from hopper_asm.native_flow import LIBRARY_ENV

    def omegas() -> tuple[list[float], object]:
        a = Asm(asm_config(sigma=150.0), rng=3)
        return [a.step(d).omega_rad_s for d in np.linspace(1.41, 0.2, 400)], a._flow

    native, native_fn = omegas()
    monkeypatch.setenv(LIBRARY_ENV, str(tmp_path / "missing.so"))
    python, python_fn = omegas()
    assert native_fn.__module__ == "hopper_asm.native_flow"
    assert python_fn.__module__ != "hopper_asm.native_flow"
    assert native == python
    assert asm_mod.flow(Potential([27.5, 42.5])).__module__ != "hopper_asm.native_flow"
    (tmp_path / "not_a_library.so").write_bytes(b"\0" * 64)  # built for another machine
    monkeypatch.setenv(LIBRARY_ENV, str(tmp_path / "not_a_library.so"))
    assert omegas()[0] == native
