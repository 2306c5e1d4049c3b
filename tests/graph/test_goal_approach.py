"""The goal search's one-loop trial (science.goal.trial.asm_trial) is the graph's
trial: a composed lean trial through real rclpy gives the same distances, omegas and
summary, bit for bit, for a body and a start reading other than the defaults."""

from __future__ import annotations

import numpy as np
import yaml
from process_helpers import run_to_end

from hopper_sim.analysis.trials import load_trial, summary_row
from hopper_sim.body.robot_params import load_robot_params
from hopper_sim.common.contract import Composition
from hopper_sim.science.goal.trial import asm_trial, facing_goal


def test_the_one_loop_trial_is_the_graphs_trial_bit_for_bit(tmp_path):
    from hopper_sim.launch.trial_runner import TrialSpec

    base = load_robot_params()
    body = base.replace(rotor_shaft_tilt_rad=0.3, rotor_offset_y_m=-0.04)
    model = tmp_path / "robot.yaml"
    model.write_text(yaml.safe_dump(body.to_dict()))
    goal = facing_goal(np.pi)  # the start reading "facing -x": the goal turned about the start
    sim = {"model_file": str(model), "duration_s": 15.0, "goal_x_m": goal[0], "goal_y_m": goal[1],
           "tip_rate_hz": 20.0, "state_rate_hz": 0.0, "marker_rate_hz": 0.0}  # fmt: skip
    overrides = {"sim": sim, "asm": {"seed": 1, "sigma": 200.0}}
    run = tmp_path / "run"
    spec = TrialSpec(run_dir=run, overrides=overrides, composition=Composition.COMPOSED)
    codes, _ = run_to_end(spec)
    assert set(codes.values()) == {0}, codes
    graph = load_trial(run)
    core = asm_trial(load_robot_params(model), 200.0, 1, 15.0, goal_m=goal, keep_path=True)
    assert graph.report.complete
    assert graph.d[:-1] == list(core.distance_m)
    assert graph.cmd[:-1] == list(core.omega_rad_s)  # the answer to the last reading is not applied
    assert core.row["switches"] > 0  # sigma 200 leaves the first well within 15 s
    row = summary_row(graph)
    for k in ("mean_distance_m", "min_distance_m", "final_distance_m", "switches", "unstable"):
        assert row[k] == core.row[k], k
