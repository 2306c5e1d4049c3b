"""Guidance (science/guidance): the goals around the start, a trial's figures against a
goal, the heading's turns, the statements, the table's arms and advantage, the control's
path blind to its goal, and the command line's refusals."""

from __future__ import annotations

import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from hopper_sim.science.guidance import score, statements
from hopper_sim.science.guidance.config import load_config
from hopper_sim.science.guidance.run import kind, tasks
from hopper_sim.science.guidance.screen import box_points, closest, passing
from hopper_sim.science.guidance.trials import Arm, approach, bearing_goals, goal_bearing_deg

D0 = math.hypot(1.0, 1.0)


def test_bearing_goals_turn_the_paper_goal_about_the_start():
    goals = bearing_goals((1.0, 1.0), 8)
    assert goals[0] == (1.0, 1.0)
    assert [round(goal_bearing_deg(g)) % 360 for g in goals] == [45, 90, 135, 180, 225, 270, 315, 0]
    assert np.allclose([math.hypot(*g) for g in goals], D0)
    assert np.allclose(goals[2], (-1.0, 1.0)) and np.allclose(goals[4], (-1.0, -1.0))


def test_approach_reads_the_path_against_one_goal():
    t = np.arange(0.0, 10.0, 0.05)
    xy = np.c_[np.linspace(0.0, 1.0, len(t)), np.zeros(len(t))]  # straight to (1, 0)
    a = approach(t, xy, (1.0, 0.0), (0.3, 0.5))
    assert a["final_m"] == pytest.approx(0.0) and a["min_m"] == pytest.approx(0.0)
    assert a["first_0.5_s"] == pytest.approx(t[np.argmax(xy[:, 0] >= 0.5)])
    assert a["first_0.3_s"] > a["first_0.5_s"]
    far = approach(t, xy, (-1.0, 0.0), (0.3,))
    assert far["first_0.3_s"] is None and far["min_m"] == pytest.approx(1.0)
    assert far["mean_m"] == pytest.approx(1.5, abs=0.01)


def test_turns_see_both_ways_and_not_the_hop_wobble():
    t = np.arange(0.0, 100.0, 0.05)
    wobble = 0.1 * np.sin(2 * math.pi * 4.0 * t)  # +-5.7 deg at the hop's 4 Hz
    net, rise, fall = statements.turns_deg(t, wobble, 5.0)
    assert max(rise, fall) < 1.0 and abs(net) < 1.0
    there_and_back = np.radians(30.0) * np.sin(2 * math.pi * t / 100.0)
    _net, rise, fall = statements.turns_deg(t, there_and_back + wobble, 5.0)
    assert rise > 25.0 and fall > 50.0
    one_way = np.radians(0.5) * t  # 0.5 deg/s, one way only
    net, rise, fall = statements.turns_deg(t, one_way, 5.0)
    assert net == pytest.approx(47.5, abs=1.0) and fall < 1e-6


def test_slow_wander_needs_the_spread_and_both_ways():
    st = load_config()["statements"]["slow_wander"]
    wander = [{"net_deg": n, "rise_deg": 20.0, "fall_deg": 20.0} for n in (-60, -10, 30, 70)]
    assert statements.slow_wander(wander, st)["slow_wander_holds"]
    same = [{"net_deg": n, "rise_deg": 20.0, "fall_deg": 20.0} for n in (40, 41, 42, 43)]
    assert not statements.slow_wander(same, st)["slow_wander_holds"]  # no spread
    one_way = [{**r, "fall_deg": 2.0} for r in wander]
    assert not statements.slow_wander(one_way, st)["slow_wander_holds"]


def test_starts_8b_is_a_share_inside_the_fixed_band():
    st = load_config()["statements"]["starts_8b"]
    assert statements.starts_8b([0, 0, 3, 5], st) == {
        "starts_8b_share": 0.5,
        "starts_8b_holds": True,
    }
    assert not statements.starts_8b([0] * 19 + [1], st)["starts_8b_holds"]  # 5 %: the edge
    assert not statements.starts_8b([2] * 10, st)["starts_8b_holds"]


def _cell(mean, mn, first03=None):
    return {"mean_m": mean, "min_m": mn, "final_m": mean, "min_time_s": 1.0,
            "first_0.3_s": first03, "first_0.5_s": first03}  # fmt: skip


def _rows(fb, ct, label="L", sigma=150.0):
    """Store rows of a measurement: fb[seed][goal] and ct[seed][goal] mean distances."""
    rows = {}
    for i, (f, c) in enumerate(zip(fb, ct, strict=True)):
        for j, m in enumerate(f):
            rows[(label, kind(Arm.FEEDBACK, j), sigma, i)] = {"goals": {str(j): _cell(m, m / 2)}}
        goals = {str(j): _cell(m, m / 2, 10.0 if m < 0.5 else None) for j, m in enumerate(c)}
        rows[(label, kind(Arm.CONTROL), sigma, i)] = {"goals": goals}
    return rows


def test_table_gives_both_arms_and_the_advantage_over_seeds():
    cfg = {"bearings": 2, "near_m": [0.3, 0.5]}
    fb = [[1.0, 1.2], [0.8, 1.0], [1.1, 1.3]]
    ct = [[1.4, 1.4], [0.4, 1.4], [1.4, 1.4]]
    tab = score.table(_rows(fb, ct), "L", cfg, [150.0], [0, 1, 2])
    by_goal = {r["goal"]: r for r in tab}
    allr = by_goal[score.ALL]
    diffs = [np.mean(np.subtract(c, f)) for f, c in zip(fb, ct, strict=True)]
    assert allr["advantage_m"] == pytest.approx(np.mean(diffs))
    assert allr["advantage_se_m"] == pytest.approx(np.std(diffs, ddof=1) / math.sqrt(3))
    assert allr["feedback_avg_m"] == pytest.approx(np.mean(fb))
    seed_means = np.mean(ct, axis=1)  # the control's goals share a path: a seed is the draw
    assert allr["control_avg_se_m"] == pytest.approx(np.std(seed_means, ddof=1) / math.sqrt(3))
    assert allr["control_within_0.3_share"] == pytest.approx(1 / 6)
    assert allr["control_first_0.3_s"] == pytest.approx(10.0)
    assert by_goal[0]["feedback_trials"] == 3 and allr["control_trials"] == 6


def test_table_counts_only_seeds_whose_every_task_is_stored():
    cfg = {"bearings": 2, "near_m": [0.3]}
    rows = _rows([[1.0, 1.0], [1.0, 1.0]], [[1.2, 1.2], [1.2, 1.2]])
    del rows[("L", kind(Arm.FEEDBACK, 1), 150.0, 1)]
    tab = score.table(rows, "L", cfg, [150.0], [0, 1])
    assert {r["seeds"] for r in tab} == {1}


def test_tasks_run_the_control_once_a_seed_against_every_goal():
    cfg = {"bearings": 8, "duration_s": 250.0, "near_m": [0.3, 0.5]}
    t = tasks("L", None, (1.0, 1.0), {}, cfg, [150.0], [3000, 3001])
    kinds = sorted({k[1] for k in t})
    assert kinds == ["control", *(f"feedback:{j}" for j in range(8))]
    assert len(t) == 2 * 9
    ctl = next(v for k, v in t.items() if k[1] == "control")[1]
    assert ctl[1] == "control" and ctl[5] == list(range(8))


def test_the_control_path_does_not_depend_on_its_goal():
    """Two goals at the same distance, the control on the same seed: the same path, bit
    for bit (why one control trial a seed is scored against every goal)."""
    from hopper_sim.body.robot_params import load_robot_params
    from hopper_sim.science.guidance.trials import guidance_trial

    p = load_robot_params(None)
    goals = bearing_goals((1.0, 1.0), 4)
    a = guidance_trial(p, "control", 150.0, 7, goals, [0, 2], 4.0, {}, (0.3,))
    b = guidance_trial(p, "control", 150.0, 7, goals, [2, 0], 4.0, {}, (0.3,))
    assert a["goals"] == b["goals"]
    f = guidance_trial(p, "feedback", 150.0, 7, goals, [0], 4.0, {}, (0.3,))
    assert f["goals"]["0"]["mean_m"] != a["goals"]["0"]["mean_m"]  # A = k/d moved it


def test_box_points_are_a_prefix_and_inside_the_box():
    cfg = load_config()
    a, b = box_points(cfg, 5), box_points(cfg, 9)
    assert a == b[:5]
    for x in b:
        for name, (lo, hi) in cfg["box"].items():
            assert lo <= x[name] <= hi


def test_closest_puts_passing_bodies_first_and_refused_last():
    cfg = load_config()
    ok = {"slow_spread_deg": 40.0, "slow_both_ways_share": 0.6, "fast_radius_m": 3.0,
          "slow_wander_holds": True, "fast_straight_holds": True, "error": ""}  # fmt: skip
    near = {**ok, "fast_radius_m": 2.5, "fast_straight_holds": False}
    far = {**ok, "slow_spread_deg": 3.0, "slow_wander_holds": False}
    bad = {"error": "robot unstable while settling"}
    rows = [far, bad, near, ok]
    assert closest(rows, cfg, 4) == [ok, near, far, bad]
    assert passing(rows) == [ok]


@pytest.mark.parametrize(
    "argv, says",
    [
        (["report", "/nonexistent/dir"], "no stored trials"),
        (["run", "--out", "X", "--trials", "held"], "invalid choice"),
        (["map", "--out", "X", "--top", "0"], "--top"),
        (["run", "--out", "X", "--params", "/nonexistent.yaml"], "nonexistent"),
        (["wander", "--out", "X", "--search", "/nonexistent/dir"], "no search here"),
        (["wander", "--out", "X", "--search", "Y", "--noise-gains", "11"], "--noise-gains"),
    ],
)
def test_cli_refuses_bad_input_in_one_line(tmp_path, argv, says):
    argv = [a.replace("X", str(tmp_path / "out")) for a in argv]
    r = subprocess.run([sys.executable, "-m", "hopper_sim.science.guidance.cli", *argv],
                       capture_output=True, text=True, timeout=60)  # fmt: skip
    assert r.returncode == 2, r.stderr
    assert len(r.stderr.strip().splitlines()) == 1 and says in r.stderr, r.stderr
    assert "Traceback" not in r.stderr
    assert not (tmp_path / "out").exists()


def test_every_verb_parses_and_runs_a_command():
    from hopper_sim.science.guidance import cli

    assert set(cli.COMMANDS) == set(cli.VERBS)
    for verb in cli.VERBS:
        with pytest.raises(SystemExit) as e:
            cli.parse_args([verb, "--help"])
        assert e.value.code == 0


# ------------------------------------------------------------------- the body search
def _body_row(statements=1.0, radius=5.0, speed=20.0, slow_rate=-3.0, slow_speed=5.0,
              error=None):  # fmt: skip
    if error:
        return {"error": error}
    return {"statements": statements, "fast_radius_m": radius, "fast_speed_mm_s": speed,
            "slow_rate_deg_s": slow_rate, "slow_speed_mm_s": slow_speed}  # fmt: skip


def test_search_can_ask_for_a_slow_gait_nearly_still():
    from hopper_sim.science.guidance.search import cost, passes

    cfg = load_config()
    assert cfg["search"]["slow_speed_max_mm_s"] is None  # by default, Sec. 3.2's band alone
    assert passes(_body_row(slow_speed=8.0), cfg, 2.0)
    before = cost(_body_row(slow_speed=8.0), cfg, 2.0)
    cfg["search"]["slow_speed_max_mm_s"] = 3.0
    assert not passes(_body_row(slow_speed=8.0), cfg, 2.0)
    assert passes(_body_row(slow_speed=2.5), cfg, 2.0)
    assert cost(_body_row(slow_speed=8.0), cfg, 2.0) > before
    assert cost(_body_row(slow_speed=2.5), cfg, 2.0) == before


def test_search_cost_orders_what_the_body_statements_say():
    from hopper_sim.science.guidance.search import REFUSED, cost, passes

    cfg = load_config()
    gate = 2.0
    good = _body_row()
    assert passes(good, cfg, gate)
    assert not passes(_body_row(statements=2.5), cfg, gate)  # Sec. 3.2 above the gate
    assert not passes(_body_row(radius=1.0), cfg, gate)  # the fast gait circles
    assert not passes(_body_row(slow_rate=0.5), cfg, gate)  # the slow gait hardly turns
    assert passes(_body_row(slow_rate=2.5), cfg, gate)  # either way
    assert not passes(_body_row(error="unstable"), cfg, gate)
    assert cost(_body_row(error="x"), cfg, gate) == REFUSED
    # more excess, more shortfall, less speed, or nearer the gate: each costs more
    assert cost(good, cfg, gate) < cost(_body_row(statements=2.5), cfg, gate)
    assert cost(good, cfg, gate) < cost(_body_row(radius=1.0), cfg, gate)
    assert cost(good, cfg, gate) < cost(_body_row(slow_rate=1.0), cfg, gate)
    assert cost(good, cfg, gate) < cost(_body_row(speed=2.0), cfg, gate)
    assert cost(_body_row(statements=0.5), cfg, gate) < cost(good, cfg, gate)


def test_search_chooses_passing_bodies_apart():
    from hopper_sim.science.box import Box
    from hopper_sim.science.guidance.search import chosen

    box = Box.of({"a": [0.0, 1.0], "b": [0.0, 1.0]})
    rows = [
        {"cid": "near", "a": 0.50, "b": 0.51, "cost": -0.4, "passes": True},
        {"cid": "best", "a": 0.50, "b": 0.50, "cost": -0.5, "passes": True},
        {"cid": "far", "a": 0.90, "b": 0.10, "cost": -0.1, "passes": True},
        {"cid": "fails", "a": 0.10, "b": 0.90, "cost": -0.9, "passes": False},
    ]
    assert [r["cid"] for r in chosen(rows, 3, box, apart=0.1)] == ["best", "far"]
    assert [r["cid"] for r in chosen(rows, 1, box, apart=0.0)] == ["best"]


def test_search_resumes_without_running_a_body_again(tmp_path, monkeypatch):
    from concurrent.futures import ThreadPoolExecutor

    from hopper_sim.body.robot_params import load_robot_params
    from hopper_sim.science.guidance import search as se

    ran = []

    def fake_task(params, _gate_cfg, _cfg, _asm):  # stage 1 without physics
        ran.append(params.motor_mass_kg)
        return _body_row(radius=10.0 * params.motor_mass_kg / 0.05)

    monkeypatch.setattr(se, "body_task", fake_task)
    cfg = load_config()
    cfg["search"]["optimizer"] = {"population": 4, "sigma0": 0.2}
    base = load_robot_params()
    with ThreadPoolExecutor(2) as pool:
        se.BodySearch(cfg, base, {}, tmp_path).run(2, pool, log=lambda _m: None)
        first = len(ran)
        s = se.BodySearch(cfg, base, {}, tmp_path)  # a new process: the state on disk
        assert s.generation == 2
        s.run(2, pool, log=lambda _m: None)
        assert len(ran) == first  # nothing run again
        s.run(3, pool, log=lambda _m: None)
    rows = s.rows()
    assert len(rows) == 12 and {r["generation"] for r in rows} == {0, 1, 2}
    assert all(r["cost"] == se.cost(r, cfg, s.gate) for r in rows)


def test_wander_measures_each_body_at_each_gain_once(monkeypatch):
    from concurrent.futures import ThreadPoolExecutor

    from hopper_sim.body.robot_params import load_robot_params
    from hopper_sim.science.goal.store import TrialStore
    from hopper_sim.science.guidance import screen as sc

    ran = []

    def fake_task(_params, _cfg, asm):  # the wander without physics: more gain, more spread
        ran.append(asm["noise_gain"])
        g = asm["noise_gain"]
        return {"slow_spread_deg": 10.0 * g, "slow_both_ways_share": 0.0,
                "slow_wander_holds": g >= 3.0, "slow_switches_median": 0.0}  # fmt: skip

    monkeypatch.setattr(sc, "wander_task", fake_task)
    base = load_robot_params()
    found = {"a": ({}, base), "b": ({}, base)}
    store = TrialStore(Path("/nonexistent/never-written.jsonl"))
    store.put = lambda row: store.rows.__setitem__(
        (row["cid"], row["kind"], row["sigma"], row["seed"]), row
    )
    with ThreadPoolExecutor(2) as pool:
        rows = sc.wander(pool, store, found, load_config(), {"k": 1.0}, [1.3, 3.0])
        again = sc.wander(pool, store, found, load_config(), {"k": 1.0}, [1.3, 3.0])
    assert sorted(ran) == [1.3, 1.3, 3.0, 3.0]  # once a body and gain: stored, not rerun
    assert rows == again and [(r["cid"], r["noise_gain"]) for r in rows] == [
        ("a", 1.3),
        ("a", 3.0),
        ("b", 1.3),
        ("b", 3.0),
    ]
    assert [r["slow_wander_holds"] for r in rows] == [False, True, False, True]


def test_the_trial_sets_never_share_a_number():
    """The held-out check is in no other set: not the tuning's, not the first check's,
    not the statements', not the goal search's."""
    from hopper_sim.science.goal.candidates import load_config as goal_search_config

    cfg, gs = load_config(), goal_search_config()
    sets = {**cfg["trials"], "slow_wander": cfg["statements"]["slow_wander"]["trials"],
            "goal_tuning": gs["seeds"]["tuning_trials"],
            "goal_held_out": gs["seeds"]["held_out_trials"]}  # fmt: skip
    names = list(sets)
    for i, a in enumerate(names):
        for b in names[i + 1 :]:
            assert not set(sets[a]) & set(sets[b]), (a, b)


@pytest.mark.parametrize("asked, runs", [("tuning", "check"), ("check", "check"),
                                         ("first_check", "first_check")])  # fmt: skip
def test_the_check_runs_held_out_trials_only(tmp_path, monkeypatch, asked, runs):
    from hopper_sim.science.guidance import cli, graph

    seen = {}
    monkeypatch.setattr(graph, "run_check", lambda *a: seen.setdefault("trials", a[8]))
    monkeypatch.setattr(cli, "cmd_report", lambda _args: 0)
    args = cli.parse_args(["check", "--out", str(tmp_path / "c"), "--trials", asked])
    assert cli.cmd_check(args) == 0
    assert seen["trials"] == [int(t) for t in load_config()["trials"][runs]]
