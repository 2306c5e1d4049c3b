"""run_demo's experiments in one registry (``launch.experiments``): every choice makes
its jobs from a ``Setting``, each job named, seeded and labelled as the campaign
functions make them, and the paper's setting agrees with the nodes' YAML defaults."""

from __future__ import annotations

import pytest

from hopper_sim.common import paper
from hopper_sim.common.seeds import trial_seed
from hopper_sim.launch.experiments import (
    CHOICES,
    EXPERIMENTS,
    TRIAL,
    Setting,
    characterize_jobs,
    experiment_jobs,
    grid_jobs,
    noise_sweep_jobs,
)
from hopper_sim.nodes.sim_params import sim_params


def test_the_choices_are_the_trial_and_the_registry():
    assert CHOICES == (TRIAL, "characterize", "noise-sweep", "grid")
    assert [e.name for e in EXPERIMENTS.values()] == list(CHOICES[1:])


@pytest.mark.parametrize(
    "name, direct",
    [
        ("characterize", lambda s: characterize_jobs(s.omegas, s.duration_s, s.extra)),
        ("noise-sweep", lambda s: noise_sweep_jobs(s.sigmas, s.trials, s.duration_s, s.extra)),
        ("grid", lambda s: grid_jobs(s.sigmas, s.grid, s.trials, s.duration_s, s.extra)),
    ],
)
def test_an_experiments_jobs_are_its_campaign_functions(name, direct):
    setting = Setting(3.0, {"sim": {"seed": 1}}, (50.0, 200.0), 2, (10.0, 27.5), {"k": [1.0, 2.0]})
    jobs = experiment_jobs(name, setting)
    assert [(j.name, j.overrides, j.labels) for j in jobs] == [
        (j.name, j.overrides, j.labels) for j in direct(setting)
    ]
    assert all(j.figure is EXPERIMENTS[name].trial_figure for j in jobs)


def test_a_sweeps_jobs_are_trial_major_and_seeded_by_sigma_and_trial():
    jobs = experiment_jobs("noise-sweep", Setting(2.0, trials=2))
    assert [j.name for j in jobs][:5] == [
        "sigma50_trial00", "sigma100_trial00", "sigma150_trial00", "sigma200_trial00",
        "sigma50_trial01",
    ]  # fmt: skip
    for job in jobs:
        asm = job.overrides["asm"]
        assert asm["seed"] == trial_seed(asm["sigma"], int(job.labels["trial"]))
        assert job.overrides["sim"]["duration_s"] == 2.0 and job.figure


def test_a_grids_cells_see_the_same_seeds():
    jobs = experiment_jobs("grid", Setting(2.0, sigmas=(150.0,), trials=1, grid={"k": [1.0, 2.0]}))
    assert [j.name for j in jobs] == ["sigma150_k1_trial00", "sigma150_k2_trial00"]
    assert len({j.overrides["asm"]["seed"] for j in jobs}) == 1
    assert [j.labels["k"] for j in jobs] == ["1", "2"]


def test_the_papers_setting_is_the_sim_nodes_default():
    """common/paper.py states Sec. 4's setting once for the code; the sim node's YAML
    carries the same values as its defaults."""
    sim = sim_params()
    assert sim["duration_s"] == paper.TRIAL_DURATION_S
    assert (sim["goal_x_m"], sim["goal_y_m"]) == paper.GOAL_XY_M


def test_each_experiment_says_what_its_analysis_wrote(tmp_path):
    """run_demo reads the line from the registry: one per experiment, no name compared."""
    from hopper_sim.launch.experiments import EXPERIMENTS

    grid = Setting(2.0, grid={"k": [1.0, 2.0]})
    cell = {"sigma": 150.0, "k": 2.0, "mean_distance_m": 1.2, "min_distance_m": 0.6,
            "unstable_pct": 0.0, "trials": 4}  # fmt: skip
    assert "best: sigma = 150, k = 2: average distance 1.200 m" in EXPERIMENTS["grid"].said(
        tmp_path, grid, [cell], 12.0
    )
    assert "3 trials" in EXPERIMENTS["noise-sweep"].said(tmp_path, grid, [{}] * 3, 5.0)
    assert "characterization.csv" in EXPERIMENTS["characterize"].said(tmp_path, grid, [], 5.0)


def test_control_trials_hold_a_at_k_over_d0_on_the_same_noise():
    """--control: each trial followed by its control, the same seed and body, A held at
    the grid point's k over the start's distance; the arm a label of both."""
    import math

    setting = Setting(2.0, sigmas=(150.0,), trials=1, grid={"k": [2.0]}, control=True)
    jobs = experiment_jobs("grid", setting)
    assert [j.name for j in jobs] == ["sigma150_k2_trial00", "sigma150_k2_control_trial00"]
    feedback, control = jobs
    assert (feedback.labels["control"], control.labels["control"]) == ("0", "1")
    assert control.overrides["asm"]["seed"] == feedback.overrides["asm"]["seed"]
    assert "activity" not in feedback.overrides["asm"]
    assert control.overrides["asm"]["activity"] == "constant"
    d0 = math.hypot(*paper.GOAL_XY_M)
    assert control.overrides["asm"]["constant_a"] == pytest.approx(2.0 / d0)
    far = Setting(2.0, extra={"sim": {"goal_x_m": 3.0, "goal_y_m": 4.0}}, sigmas=(50.0,),
                  control=True)  # fmt: skip
    assert experiment_jobs("noise-sweep", far)[1].overrides["asm"]["constant_a"] == 0.2
    # the characterization has no control to run
    assert not EXPERIMENTS["characterize"].controllable


def test_the_advantage_pairs_the_arms_by_trial():
    from hopper_sim.analysis.campaign_analysis import advantage

    rows = [{"sigma": 150.0, "k": 1.0, "trial": t, "control": c, "mean_distance_m": m}
            for t, c, m in ((0, 0, 1.0), (0, 1, 1.5), (1, 0, 1.2), (1, 1, 1.3),
                            (2, 0, 0.9))]  # fmt: skip
    (r,) = advantage(rows, ["k", "control"])
    assert r["pairs"] == 2 and r["where"] == ", k = 1"
    assert r["advantage_m"] == pytest.approx(0.3)
    assert r["advantage_se_m"] == pytest.approx(0.2)  # sd 0.283 of (0.5, 0.1), over sqrt 2
