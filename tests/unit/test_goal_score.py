"""The goal-approach score on synthetic summaries, the search's bookkeeping (no physics)."""

from __future__ import annotations

import math

import pytest

from hopper_sim.analysis.goal_score import SIGMAS, goal_score
from hopper_sim.science.goal.candidates import candidate_id, facing_rad, load_config, seeds
from hopper_sim.science.goal.store import TrialStore, run_tasks
from hopper_sim.science.goal.trial import facing_goal


def rows(avg: dict, mins: dict, switches: dict, n: int = 4, spread: float = 0.01) -> list[dict]:
    out = []
    for s in SIGMAS:
        for i in range(n):
            wobble = spread * (i - (n - 1) / 2)
            sw = switches[s] + i if switches[s] else 0  # none means none in every trial
            out.append(
                {"sigma": s, "mean_distance_m": avg[s] + wobble,
                 "min_distance_m": mins[s] + wobble, "switches": sw}
            )  # fmt: skip
    return out


PAPER = rows(
    avg={50.0: 1.5, 100.0: 1.45, 150.0: 1.1, 200.0: 1.3},
    mins={50.0: 1.3, 100.0: 1.2, 150.0: 0.6, 200.0: 0.8},
    switches={50.0: 0, 100.0: 2, 150.0: 30, 200.0: 200},
)


def test_figure_9s_shape_scores_zero_and_every_term_is_printed():
    sc = goal_score(PAPER)
    assert sc.holds and sc.total == 0.0
    text = "\n".join(sc.lines())
    for name in sc.terms:
        assert name in text
    assert "sigma 150: 4 trials, average 1.100" in text


def test_each_statement_that_fails_costs_what_it_misses():
    worse = [dict(r) for r in PAPER]
    for r in worse:
        if r["sigma"] == 150.0:
            r["mean_distance_m"] += 0.5  # 1.6 m: above sigma 50's 1.5 and 100's 1.45
    sc = goal_score(worse)
    assert sc.terms["avg150_below_50"] == pytest.approx(0.1 + 0.02)
    assert sc.terms["avg150_below_100"] == pytest.approx(0.15 + 0.02)
    assert sc.terms["avg150_vs_200"] > 0.25
    assert sc.terms["min150_below_50"] == 0.0 and not sc.holds


def test_the_ladder_terms():
    still = rows(avg={s: 1.0 for s in SIGMAS}, mins={s: 1.0 for s in SIGMAS},
                 switches={50.0: 0, 100.0: 0, 150.0: 0, 200.0: 5})  # fmt: skip
    still[1]["switches"] = 3  # one sigma-50 trial of four leaves the first well
    sc = goal_score(still)
    assert sc.terms["still_at_50"] == 0.25
    assert sc.terms["switching_at_200"] == pytest.approx(1 - 6.5 / 20)


def test_a_sweep_without_a_sigma_is_refused():
    with pytest.raises(ValueError, match="sigma 200"):
        goal_score([r for r in PAPER if r["sigma"] != 200.0])


def test_facing_turns_the_goal_about_the_start():
    assert facing_goal(0.0) == (1.0, 1.0)
    x, y = facing_goal(math.pi)
    assert x == pytest.approx(-1.0) and y == pytest.approx(-1.0)
    x, y = facing_goal(math.pi / 2)  # facing +y: the goal is ahead-right
    assert x == pytest.approx(1.0) and y == pytest.approx(-1.0)


def test_tuning_and_held_out_seeds_never_meet():
    cfg = load_config()
    tuning = {seed for *_, seed in seeds(cfg, held_out=False)}
    held = {seed for *_, seed in seeds(cfg, held_out=True)}
    n = len(cfg["sigmas"])  # the paper's four and the axis past them
    assert n >= 7 and set(cfg["sigmas"]) >= {50.0, 100.0, 150.0, 200.0, 250.0, 300.0, 400.0}
    assert len(tuning) == n * len(cfg["seeds"]["tuning_trials"])
    assert len(held) == n * 20 and not tuning & held


def test_the_store_keeps_what_ran_and_a_cut_line_runs_again(tmp_path):
    path = tmp_path / "trials.jsonl"
    store = TrialStore(path)
    store.put({"cid": "a", "kind": "trial", "sigma": 50.0, "seed": 1, "switches": 0})
    with open(path, "a") as f:
        f.write('{"cid": "a", "kind": "trial", "sigma": 50.0, "se')  # killed mid-write
    again = TrialStore(path)
    assert list(again.rows) == [("a", "trial", 50.0, 1)]
    ran = []

    class Pool:  # runs at once, counting what it was given
        def submit(self, fn, *args):
            from concurrent.futures import Future

            ran.append(args)
            f = Future()
            f.set_result(fn(*args))
            return f

    tasks = {("a", "trial", 50.0, 1): (dict, ()), ("a", "trial", 50.0, 2): (dict, ())}
    run_tasks(Pool(), tasks, again)
    assert len(ran) == 1 and ("a", "trial", 50.0, 2) in TrialStore(path).rows


def test_a_candidate_id_is_stable_and_the_facing_reading_is_discrete():
    x = {"motor_mass_kg": 0.04, "facing": 0.2}
    assert candidate_id(x) == candidate_id(dict(reversed(x.items())))
    assert facing_rad({"facing": 0.49}) == 0.0
    assert facing_rad({"facing": 0.5}) == math.pi
