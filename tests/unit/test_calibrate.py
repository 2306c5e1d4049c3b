"""The calibration CLI on a tiny configuration: every candidate scored and written, the
best one's robot values, the search figure, a resumed run that goes on where it stopped,
and one clear line for a bad argument."""

from __future__ import annotations

import csv
import math

import pytest
import yaml
from conftest import REPO

from hopper_sim.science.calibration.cli import main

TINY = REPO / "tests" / "data" / "calibration_tiny.yaml"


def rows(out):
    with open(out / "evaluations.csv", newline="") as f:
        return list(csv.DictReader(f))


def test_calibration_scores_every_candidate_and_resumes(tmp_path, capsys):
    out = tmp_path / "cal"
    assert (
        main(["--config", str(TINY), "--generations", "1", "--seed", "3", "--out", str(out)]) == 0
    )
    first = rows(out)
    assert len(first) == 4 and {r["generation"] for r in first} == {"0"}
    for r in first:
        assert math.isfinite(float(r["total"])) and float(r["total"]) >= 0
        assert 0.035 <= float(r["motor_mass_kg"]) <= 0.045
        assert float(r["fast_speed_mm_s"]) > 0 and r["seed"] == "3"
    best = yaml.safe_load((out / "best.yaml").read_text())
    assert best["score"] == min(float(r["total"]) for r in first)
    assert 0.035 <= best["motor_mass_kg (derived)"] <= 0.045  # the foot took the rest of M
    assert (out / "search.png").stat().st_size > 0 and (out / "tradeoff.png").stat().st_size > 0
    # the same --out again without --resume is refused, before anything runs
    assert main(["--config", str(TINY), "--out", str(out)]) == 2
    assert "pass --resume" in capsys.readouterr().err
    again = ["--config", str(TINY), "--generations", "2", "--seed", "3", "--resume"]
    assert main([*again, "--out", str(out)]) == 0
    second = rows(out)
    assert second[:4] == first and [r["generation"] for r in second[4:]] == ["1"] * 4
    # a file of another version (a column fewer) is not appended to with shifted columns
    csv_path = out / "evaluations.csv"
    lines = csv_path.read_text().splitlines()
    csv_path.write_text("\n".join([lines[0].replace(",note", "")] + lines[1:]) + "\n")
    capsys.readouterr()  # the resumed run's progress bar
    assert main([*again[:3], "3", *again[4:], "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "other columns" in err[0]


def test_bad_reading_is_one_line_and_writes_nothing(tmp_path, capsys):
    out = tmp_path / "cal"
    assert main(["--config", str(TINY), "--reading", "nonsense", "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--reading must be one of" in err[0]
    assert not out.exists()


def test_a_candidate_scores_as_its_worst_variant():
    """Knife edge: the nominal body meets every target, the perturbed one barely moves
    at 27.5 rad/s; the candidate's attractor score is the perturbed one's."""
    from hopper_sim.science.calibration.statements import Probe, load_config, score

    cfg = load_config(TINY)
    still = Probe(15.0, False, 1e-5, 0.0, 1.0, 1e-3, 1e-3)
    slow_ok = Probe(27.5, False, 4e-3, 0.03, 0.6, 4e-3, 9e-3)  # 4 mm/s, turning, z-heavy
    slow_stuck = Probe(27.5, False, 4e-5, 0.03, 0.6, 4e-3, 9e-3)  # 0.04 mm/s
    fast = Probe(42.5, False, 30e-3, 0.005, 0.1, 30e-3, 5e-3)  # 30 mm/s, straight, x-heavy
    runs = {("nominal", 15.0): still, ("nominal", 27.5): slow_ok, ("nominal", 42.5): fast}
    assert score(runs, cfg)["total"] == 0.0
    cfg["perturbations"]["motor_plus_10pc"] = {"motor_scale": 1.1}
    runs |= {("motor_plus_10pc", 15.0): still, ("motor_plus_10pc", 42.5): fast}
    runs[("motor_plus_10pc", 27.5)] = slow_stuck
    s = score(runs, cfg)
    assert s["worst_variant"] == "motor_plus_10pc"
    assert s["total"] == pytest.approx(math.log10(1e-3 / 4e-5))  # 1.4 decades below 1 mm/s


def test_the_attractors_run_long_and_their_heading_rate_is_the_long_run_fit():
    """A heading that turns 1 deg/s under a wobble of 3 deg: the fit over t >= 10 s finds
    the turn. The attractor probes run ``attractor_duration_s``, the others ``duration_s``."""
    import numpy as np

    from hopper_sim.analysis.motion import heading_rate_fit
    from hopper_sim.science.calibration.statements import load_config, run_duration_s

    t = np.arange(0.0, 40.0, 0.05)
    heading = np.radians(1.0) * t + 0.05 * np.sin(2 * np.pi * t / 3.0 + 1.0)
    assert math.degrees(heading_rate_fit(t, heading, 10.0)) == pytest.approx(1.0, abs=0.05)
    # wrapped headings are unwrapped first
    wrapped = np.angle(np.exp(1j * (np.radians(30.0) * t)))
    assert math.degrees(heading_rate_fit(t, wrapped, 10.0)) == pytest.approx(30.0, rel=1e-6)
    assert math.isnan(heading_rate_fit(t[:100], heading[:100], 10.0))  # nothing after 10 s
    cfg = load_config()
    assert run_duration_s(cfg, cfg["probes"]["slow"]) == cfg["attractor_duration_s"] >= 20.0
    assert run_duration_s(cfg, cfg["probes"]["fast"]) == cfg["attractor_duration_s"]
    assert run_duration_s(cfg, cfg["probes"]["still"][0]) == cfg["duration_s"]
    assert run_duration_s(load_config(TINY), 27.5) == 10.0  # no attractor_duration_s: 10 s


def test_the_bench_times_a_bodys_calibration_runs_with_each_physics_step():
    """Row 9 of hopper-bench: body evaluations per minute, every run of a body's run list
    (here three short runs, each still settled first as a calibration's are)."""
    from hopper_sim.bench.rows import bench_calibration
    from hopper_sim.body.native_step import PhysicsStep
    from hopper_sim.science.calibration.statements import load_config, run_list

    cfg = load_config()
    cfg.update(duration_s=0.2, attractor_duration_s=0.2, perturbations={"nominal": {}})
    cfg["probes"].update(still=[10.0], slow_neighbours=[], fast_neighbours=[])
    assert len(run_list(cfg)) == 3
    rates = {step: bench_calibration(step, 1, cfg) for step in PhysicsStep}
    # three runs of 6.2 sim s each (4 s gravity ramp, 2 s settle, 0.2 s run) take longer
    # than 0.1 s even at 200x real time: at most 600 bodies a minute
    assert all(0 < r < 600 for r in rates.values()), rates
