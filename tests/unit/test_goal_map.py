"""The map of the searched volume (hopper_sim.science.goal.map) on synthetic bodies: the
sample covers the box, the slice holds the others at the centre, the shares and their
intervals, the influence ranking and the picture."""

from __future__ import annotations

import math

import pytest

from hopper_sim.science.goal import map as goal_map
from hopper_sim.science.goal.candidates import load_config


def test_the_sobol_sample_stays_in_the_box_and_is_repeatable():
    cfg = load_config()
    pts = goal_map.sobol_points(cfg, 16, seed=3)
    assert len(pts) == 16 and pts == goal_map.sobol_points(cfg, 16, seed=3)
    assert pts != goal_map.sobol_points(cfg, 16, seed=4)
    for k, (lo, hi) in cfg["search"].items():
        values = [p[k] for p in pts]
        assert all(lo <= v <= hi for v in values)
        assert max(values) - min(values) > 0.5 * (hi - lo)  # spread over the range


def test_the_slice_moves_two_unknowns_and_holds_the_rest():
    cfg = load_config()
    centre = {k: float(v) for k, v in cfg["start"].items()}
    pts = goal_map.slice_points(cfg, centre, ("motor_mass_kg", "rotor_shaft_tilt_rad"), 3)
    assert len(pts) == 9
    moved = ("motor_mass_kg", "rotor_shaft_tilt_rad")
    for k in moved:
        lo, hi = cfg["search"][k]
        assert sorted({p[k] for p in pts}) == pytest.approx([lo, (lo + hi) / 2, hi])
    for p in pts:
        assert all(p[k] == centre[k] for k in centre if k not in moved)


def test_wilson_interval():
    lo, hi = goal_map.wilson(0, 32)
    assert lo == 0.0 and 0.09 < hi < 0.12  # none of 32: up to ~11 %
    lo, hi = goal_map.wilson(16, 32)
    assert lo < 0.5 < hi and hi - lo < 0.36
    assert all(math.isnan(v) for v in goal_map.wilson(0, 0))


def _body(a: float, b: float, d_avg: float, statements: float = 0.5) -> dict:
    beats = int(d_avg < -0.02)
    proxies = {k: (1.0 if beats else 2.0) for k in goal_map.PROXY_COLUMNS}
    return {"a": a, "b": b, "d_avg_m": d_avg, "d_min_m": d_avg, "beats": beats,
            "statements": statements, **proxies}  # fmt: skip


def test_influence_ranks_the_unknown_the_contrast_follows_first():
    rows = [_body(a=i, b=(7 * i) % 5, d_avg=0.1 - 0.02 * i) for i in range(10)]
    rank = goal_map.influence(rows, ["b", "a"])
    assert list(rank) == ["a", "b"] and rank["a"] == pytest.approx(1.0)


def test_the_summary_counts_the_whole_box_and_the_statements_part():
    rows = [_body(0, 0, -0.1), _body(1, 0, -0.1, statements=5.0), _body(2, 1, 0.1),
            _body(3, 1, 0.0)]  # fmt: skip
    lines = goal_map.summary_lines(rows, ["a", "b"], gate=2.0)
    assert lines[0].startswith("sigma 150 beats sigma 50 on 2 of 4 bodies of the whole box: 50%")
    assert lines[1].startswith("sigma 150 beats sigma 50 on 1 of 3 bodies of the statements'")
    assert "fast_travel_deg: median 1 where 150 beats 50, 2 elsewhere" in "\n".join(lines)


def test_the_picture_is_written(tmp_path):
    sl = [_body(a, b, 0.05 * (a - b)) for b in (0.0, 1.0) for a in (0.0, 1.0)]
    vol = [_body(0.3, 0.6, -0.1), _body(0.7, 0.2, 0.1)]
    goal_map.plot(tmp_path / "map.png", vol, sl, ("a", "b"), 2)
    assert (tmp_path / "map.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_a_body_read_back_from_the_map_is_the_one_it_ran(tmp_path):
    """``score --candidate <map id>`` finds the map's row and rebuilds the same values, so
    the same id: the map writes its unknowns to the last bit."""
    from hopper_sim.science.goal.candidates import candidate_id, find_candidate

    cfg = load_config()
    names = list(cfg["search"])
    rows = []
    for p in goal_map.sobol_points(cfg, 4, seed=5):
        rows.append({"part": "volume", "cid": candidate_id(p), **p, "statements": 0.1})
    goal_map.write_csv(tmp_path / "map.csv", rows, names)
    for r in rows:
        x = find_candidate(tmp_path, cfg, r["cid"])
        assert x == {k: r[k] for k in names} and candidate_id(x) == r["cid"]
