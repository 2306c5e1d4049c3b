"""The bearing activity's room: gait directions in the body frame, the campaign table,
the comparison command (known answers, no trial run)."""

import csv
import math

import numpy as np
import pytest
import yaml

from hopper_sim.science.bearing.cli import main
from hopper_sim.science.bearing.compare import campaign_table
from hopper_sim.science.bearing.gaits import body_frame_travel


def test_a_body_walking_sideways_while_it_turns_travels_along_its_own_minus_y():
    """J moves along the body's -y while the heading turns 0.1 rad/s: in the world the
    path curves, in the body frame every second's step points at -90 deg."""
    t = np.arange(0.0, 60.0, 0.05)
    heading = 0.1 * t
    v = 0.02 * np.stack([np.sin(heading), -np.cos(heading)], axis=1)  # body -y in the world
    xy = np.cumsum(v * 0.05, axis=0)
    ang, w, span = body_frame_travel(t, xy, heading, from_s=10.0)
    assert span == pytest.approx(49.0)  # whole seconds from 10 s on
    off = np.remainder(ang + math.pi / 2 + math.pi, math.tau) - math.pi
    assert np.allclose(off, 0, atol=5e-3)  # a chord of an arc: along its middle heading
    assert np.allclose(w, 0.02, rtol=1e-3)  # 20 mm each second


def rows(sigma, finals, mins, times):
    return [
        {"sigma": sigma, "final_distance_m": f, "min_distance_m": m, "mean_distance_m": 1.0,
         "min_distance_time_s": t, "switches": 0}
        for f, m, t in zip(finals, mins, times, strict=True)
    ]  # fmt: skip


def test_the_campaign_table_counts_ends_and_approaches_within_the_reach():
    rs = rows(150, [0.2, 0.35, 1.2, 0.3], [0.1, 0.2, 0.9, 0.3], [100, 200, 50, 250])
    rs += rows(50, [1.3, 1.3], [1.2, 1.25], [250, 250])
    tab = campaign_table("bearing", rs)
    assert [r["sigma"] for r in tab] == [50.0, 150.0]
    at150 = tab[1]
    assert (at150["trials"], at150["ends_near_share"], at150["comes_near_share"]) == (4, 0.5, 0.75)
    assert at150["closest_time_s"] == 150.0
    assert at150["closest_time_se_s"] == pytest.approx(np.std([100, 200, 50, 250], ddof=1) / 2)
    old = [{k: v for k, v in r.items() if k != "min_distance_time_s"} for r in rs]
    assert math.isnan(campaign_table("k/d", old)[0]["closest_time_s"])  # an older summary


def write_csv(path, table):
    with open(path, "w", newline="") as f:
        w = csv.DictWriter(f, list(table[0]))
        w.writeheader()
        w.writerows(table)


def test_compare_writes_the_figure_and_the_table_from_curves_and_campaigns(tmp_path, capsys):
    curve = [{"sigma": s, "trials": 10, "avg_m": 1.3 - 0.001 * s, "avg_se_m": 0.01,
              "min_m": 1.0, "min_se_m": 0.02} for s in (0, 50, 100, 150)]  # fmt: skip
    write_csv(tmp_path / "curve.csv", curve)
    write_csv(tmp_path / "summary.csv", rows(150, [0.2, 1.0], [0.1, 0.9], [120, 240]))
    argv = ["compare", "--out", str(tmp_path / "out"), "--curve", f"k/d={tmp_path}/curve.csv",
            "--curve", f"bearing={tmp_path}/curve.csv",
            "--campaign", f"bearing={tmp_path}/summary.csv"]  # fmt: skip
    assert main(argv) == 0
    assert (tmp_path / "out" / "fig9_activities.png").stat().st_size > 10_000
    table = list(csv.DictReader(open(tmp_path / "out" / "comparison.csv")))
    assert table[0]["activity"] == "bearing" and float(table[0]["ends_near_share"]) == 0.5
    assert "50% end within 0.3 m" in capsys.readouterr().out
    assert main([*argv, "--sigmas", "100,150"]) == 0  # the curves' 0 and 50 left out
    assert main([*argv, "--sigmas", "0,100"]) == 2  # the campaign has none: one line
    assert len(capsys.readouterr().err.strip().splitlines()) == 1


@pytest.mark.parametrize("bad", ["nolabel.csv", "x=/does/not/exist.csv", "=a.csv"])
def test_compare_refuses_a_bad_pair_in_one_line_before_writing(bad, tmp_path, capsys):
    assert main(["compare", "--out", str(tmp_path / "out"), "--curve", bad]) == 2
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1 and "--curve" in err
    assert not (tmp_path / "out").exists()


def tune_config(tmp_path, **over):
    cfg = {"settings": [{"bearing_a_min": 0.0}, {"bearing_a_min": 0.5, "k": 2.0}],
           "sigmas": [150.0], "tuning_trials": [1000, 1001], "duration_s": 1.0} | over  # fmt: skip
    path = tmp_path / "tune.yaml"
    path.write_text(yaml.safe_dump(cfg))
    return path


@pytest.mark.parametrize(
    "over, says",
    [
        ({"tuning_trials": [1000, 7]}, "held-out"),  # trial 7 is the campaign's
        ({"settings": [{"bearing_a_min": 2.0}]}, "bearing_a_min"),
    ],  # fmt: skip
)
def test_tune_refuses_held_out_trials_and_bad_settings_in_one_line(over, says, tmp_path, capsys):
    out = tmp_path / "out"
    code = main(["tune", "--out", str(out), "--config", str(tune_config(tmp_path, **over))])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and says in err[0], err
    assert not out.exists()


def test_tune_chooses_the_lowest_average_and_a_tie_by_the_minimum():
    from hopper_sim.science.bearing.tune import choose

    tab = [{"setting": "a", "avg_m": 1.20, "min_m": 0.9},
           {"setting": "b", "avg_m": 1.2005, "min_m": 0.5},  # within 1 mm: a tie
           {"setting": "c", "avg_m": 1.30, "min_m": 0.1}]  # fmt: skip
    assert choose(tab)["setting"] == "b"
    assert choose(tab[:1] + tab[2:])["setting"] == "a"


def test_tune_runs_each_setting_on_its_trials_and_resumes_running_nothing(tmp_path, capsys):
    """Two settings x one sigma x two 1 s trials: a row each, the choice's --params file
    (the bearing activity with its values), and a second run re-runs nothing."""
    cfg, out = tune_config(tmp_path), tmp_path / "out"
    assert main(["tune", "--out", str(out), "--config", str(cfg), "--jobs", "1"]) == 0
    tab = list(csv.DictReader(open(out / "tune.csv")))
    assert [(float(r["bearing_a_min"]), float(r["k"]), int(r["trials"])) for r in tab] == [
        (0.0, 1.0, 2), (0.5, 2.0, 2)]  # fmt: skip
    chosen = yaml.safe_load((out / "chosen_params.yaml").read_text())
    assert chosen["asm"]["activity"] == "bearing"
    assert chosen["asm"]["bearing_a_min"] in (0.0, 0.5)
    lines = (out / "tune_trials.jsonl").read_text().splitlines()
    assert len(lines) == 4
    assert main(["tune", "--out", str(out), "--config", str(cfg), "--jobs", "1"]) == 0
    assert (out / "tune_trials.jsonl").read_text().splitlines() == lines
    assert "chosen: a_min" in capsys.readouterr().out
