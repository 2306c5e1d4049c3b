"""The scale of Eq. 12's noise: ``noise_gain`` in the ASM, Fig. 8's ladder statements and
band, Fig. 9's curve and where its minimum falls (no rclpy, no physics)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from hopper_asm.asm import Asm
from hopper_asm.asm_params import asm_config, asm_params
from hopper_sim.common.param_spec import ParameterError
from hopper_sim.science.noise import curve, ladder

D0 = math.sqrt(2.0)


def omegas(n: int, **overrides) -> list[float]:
    asm = Asm(asm_config(**overrides), rng=7)
    return [asm.step(D0).omega_rad_s for _ in range(n)]


def test_the_gain_scales_the_noise_and_nothing_else():
    # eps ~ N(0, (g sigma)^2): gain 2 at sigma 75 is sigma 150 at gain 1, draw for draw
    assert omegas(400, sigma=75.0, noise_gain=2.0) == omegas(400, sigma=150.0, noise_gain=1.0)
    assert omegas(400, sigma=150.0, noise_gain=1.5) != omegas(400, sigma=150.0, noise_gain=1.0)
    # gain 0: no noise, omega stays at the bottom of the first well
    assert set(omegas(50, sigma=150.0, noise_gain=0.0)) == {27.5}
    for model in ("held", "white"):
        a = omegas(200, sigma=200.0, noise_gain=0.5, noise_model=model)
        assert a == omegas(200, sigma=100.0, noise_gain=1.0, noise_model=model)


def test_the_gain_is_described_ranged_and_defaults_to_the_yamls():
    assert asm_params()["noise_gain"] == asm_config().noise_gain
    for bad in (-0.1, math.nan, 11.0):
        with pytest.raises(ParameterError, match="noise_gain"):
            asm_params(noise_gain=bad)


def test_a_ladder_trial_counts_the_passes_between_the_wells():
    still = ladder.ladder_trial(150.0, 0.0, 3000, D0, 20.0)
    assert (still.switches, still.reached_second, still.max_omega_rad_s) == (0, False, 27.5)
    busy = ladder.ladder_trial(200.0, 2.0, 3000, D0, 60.0)
    assert busy.reached_second and busy.switches >= 2 and busy.max_omega_rad_s > 42.5


def rows(sigma: float, switches: list[int]) -> list[dict]:
    return [{"sigma": sigma, "switches": s, "reached_second": s > 0} for s in switches]


CFG = ladder.load_config()["ladder"]


def test_each_statement_of_fig_8_can_fail_on_its_own():
    good = rows(50, [0] * 4) + rows(100, [0, 0, 1, 0]) + rows(150, [2, 3, 1, 4])
    good += rows(200, [30, 25, 40, 22])
    assert all(ladder.holds(good, CFG).values())
    breaks = {
        "still_8a": rows(50, [0, 1, 0, 0]),
        "starts_8b": rows(100, [0, 0, 0, 0]),  # never reached
        "alternates_8c": rows(150, [0, 1, 1, 0]),
        "frequent_8d": rows(200, [10, 12, 9, 30]),
    }
    for statement, bad in breaks.items():
        sigma = bad[0]["sigma"]
        verdict = ladder.holds([r for r in good if r["sigma"] != sigma] + bad, CFG)
        assert [k for k, v in verdict.items() if not v] == [statement]
    every = [r for r in good if r["sigma"] != 100] + rows(100, [1, 2, 1, 1])  # all reach: 8c's
    assert not ladder.holds(every, CFG)["starts_8b"]


def test_the_band_is_the_runs_of_gains_where_all_hold():
    ok, no = dict.fromkeys(ladder.STATEMENTS, True), {**dict.fromkeys(ladder.STATEMENTS, True)}
    no["still_8a"] = False
    v = {1.0: no, 1.1: ok, 1.2: ok, 1.3: no, 1.4: ok}
    assert ladder.band(v) == [(1.1, 1.2), (1.4, 1.4)]
    assert ladder.band({1.0: no}) == []
    assert ladder.grid([0.5, 0.7, 0.1]) == [0.5, 0.6, 0.7]


def test_the_ladders_trials_are_apart_from_the_goal_searchs():
    from hopper_sim.science.goal.candidates import load_config

    seeds = load_config()["seeds"]
    used = set(seeds["tuning_trials"]) | set(seeds["held_out_trials"])
    assert not used & set(CFG["trials"])


def test_the_curves_minimum_and_its_spread():
    sig = [0.0, 50.0, 100.0, 150.0, 200.0]
    avg = [1.41, 1.40, 1.30, 1.10, 1.35]
    tab = [{"sigma": s, "avg_m": a, "avg_se_m": 0.01, "min_m": a, "min_se_m": 0.2}
           for s, a in zip(sig, avg, strict=True)]  # fmt: skip
    at, spread = curve.optimum(tab, "avg_m")
    assert at == 150.0 and spread < 5.0  # a clear dip: every redraw picks it
    at, spread = curve.optimum(tab, "min_m")
    assert at == 150.0 and spread > 20.0  # errors as large as the dip: the pick wanders


def test_the_curves_table_reads_summary_rows():
    rs = [{"sigma": s, "seed": i, "unstable": 0, "mean_distance_m": 1.0 + i, "min_distance_m": 0.5,
           "switches": i} for s in (0.0, 25.0) for i in range(3)]  # fmt: skip
    tab = curve.table(rs)
    assert [r["sigma"] for r in tab] == [0.0, 25.0]
    se = np.std([1, 2, 3], ddof=1) / math.sqrt(3)
    assert tab[0]["avg_m"] == 2.0 and tab[0]["avg_se_m"] == pytest.approx(se)


def test_a_campaigns_rows_count_as_done_only_for_the_curves_own_trials(tmp_path):
    from hopper_sim.common.seeds import trial_seed
    from hopper_sim.science.goal.store import TrialStore

    keys = [("lab", "trial", 50.0, trial_seed(50.0, t)) for t in range(2)]
    summary = tmp_path / "summary.csv"
    head = "sigma,trial,seed,unstable,mean_distance_m,min_distance_m,final_distance_m,switches\n"
    summary.write_text(
        head
        + f"50,0,{trial_seed(50.0, 0)},0,1.5,1.2,1.3,0\n"
        + f"50,7,{trial_seed(50.0, 7)},0,1.5,1.2,1.3,0\n"  # not a trial of the curve
        + f"100,1,{trial_seed(50.0, 1)},0,1.5,1.2,1.3,0\n"  # another sigma
    )
    store = TrialStore(tmp_path / "curve_trials.jsonl")
    assert curve.reuse(store, "lab", keys, summary) == 1
    assert store.rows[keys[0]]["mean_distance_m"] == 1.5 and keys[1] not in store.rows
    assert curve.reuse(TrialStore(tmp_path / "curve_trials.jsonl"), "lab", keys, summary) == 0
