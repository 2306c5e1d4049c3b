"""The goal search's one-loop trial (science.goal.trial.asm_trial) is the graph's
trial: a composed lean trial through real rclpy gives the same distances, omegas and
summary, bit for bit, for a body and a start reading other than the defaults; with the
bearing activity (Sec. 5) the controller steps on the bearings the bag carries."""

from __future__ import annotations

import math

import numpy as np
import pytest
import yaml
from process_helpers import run_to_end

from hopper_asm.activity import Bearing
from hopper_asm.asm_params import asm_params
from hopper_sim.analysis.trials import decoded_messages, load_trial, summary_row
from hopper_sim.body.robot_params import load_robot_params
from hopper_sim.body.simulator import goal_bearing_rad
from hopper_sim.common import contract
from hopper_sim.common.contract import Composition
from hopper_sim.common.ros_time import stamp_ns
from hopper_sim.recording.bag_reader import ReadReport
from hopper_sim.science.goal.trial import asm_trial, facing_goal

LEAN = {"tip_rate_hz": 20.0, "state_rate_hz": 0.0, "marker_rate_hz": 0.0}


def test_the_one_loop_trial_is_the_graphs_trial_bit_for_bit(tmp_path):
    from hopper_sim.launch.trial_runner import TrialSpec

    base = load_robot_params()
    body = base.replace(rotor_shaft_tilt_rad=0.3, rotor_offset_y_m=-0.04)
    model = tmp_path / "robot.yaml"
    model.write_text(yaml.safe_dump(body.to_dict()))
    goal = facing_goal(np.pi)  # the start reading "facing -x": the goal turned about the start
    sim = {"model_file": str(model), "duration_s": 15.0, "goal_x_m": goal[0], "goal_y_m": goal[1],
           **LEAN}  # fmt: skip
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
    for k in (
        "mean_distance_m",
        "min_distance_m",
        "min_distance_time_s",
        "final_distance_m",
        "switches",
        "unstable",
    ):
        assert row[k] == core.row[k], k


def by_stamp(run, topic: str) -> dict:
    """The bag's messages of ``topic`` by header stamp (ns), decoded with its own schemas
    (a re-sent reading is the same message again)."""
    report = ReadReport()
    out = {stamp_ns(m.header.stamp): m for _t, m in decoded_messages(run, {topic}, report)}
    assert report.complete, report.describe()
    return out


def test_the_bearing_activity_steps_on_the_bearings_the_bag_carries(tmp_path):
    """A short composed trial with activity 'bearing': every reading in the bag carries a
    bearing in (-pi, pi] that is the goal's direction from the recorded pose; each ASM
    state's activity is the bearing activity of the reading of its stamp, bit for bit;
    and the one-loop trial reads the same bearings and sends the same commands."""
    from hopper_sim.launch.trial_runner import TrialSpec

    goal, sigma, seed, duration_s = (0.4, -0.3), 150.0, 2, 6.0
    asm = {"seed": seed, "sigma": sigma, "activity": "bearing", "bearing_a_min": 0.1,
           "bearing_heading_offset_rad": [math.pi]}  # fmt: skip
    sim = {"duration_s": duration_s, "goal_x_m": goal[0], "goal_y_m": goal[1], **LEAN}
    run = tmp_path / "run"
    spec = TrialSpec(run_dir=run, overrides={"sim": sim, "asm": asm},
                     composition=Composition.COMPOSED)  # fmt: skip
    codes, _ = run_to_end(spec)
    assert set(codes.values()) == {0}, codes

    readings, states = by_stamp(run, contract.GOAL_DISTANCE), by_stamp(run, contract.ASM_STATE)
    poses = by_stamp(run, contract.POSE)
    assert len(readings) == round(duration_s / 0.05) + 1 and set(states) == set(readings)
    p = asm_params(**asm)
    activity = Bearing(p["k"], p["bearing_a_min"], p["bearing_heading_offset_rad"], 2)
    for ns, g in readings.items():
        assert -math.pi < g.bearing_rad <= math.pi, ns
        pose = poses[ns].pose
        heading = 2 * math.atan2(pose.orientation.z, pose.orientation.w)
        seen = goal_bearing_rad(goal[0] - pose.position.x, goal[1] - pose.position.y, heading)
        assert math.remainder(g.bearing_rad - seen, math.tau) == pytest.approx(0, abs=1e-9), ns
        st = states[ns]
        assert st.distance_m == g.distance_m
        assert st.activity == activity(g.distance_m, 0.05, g.bearing_rad), ns
    assert len({st.activity for st in states.values()}) > 1  # the bearing moves A

    graph = load_trial(run)
    core = asm_trial(load_robot_params(), sigma, seed, duration_s, goal_m=goal,
                     asm_overrides=asm, keep_path=True)  # fmt: skip
    assert graph.bearing[:-1] == list(core.bearing_rad)
    assert graph.d[:-1] == list(core.distance_m)
    assert graph.cmd[:-1] == list(core.omega_rad_s)


def test_the_guidance_check_through_the_graph_scores_as_the_core_loop(tmp_path):
    """``hopper-guidance check``'s trials (composed graphs, their bags read back) give the
    core loop's figures against every goal, for the feedback and for the control: the
    same paths, since the graph's trials are the core loop's bit for bit."""
    from hopper_sim.science.guidance.config import load_config
    from hopper_sim.science.guidance.graph import run_check
    from hopper_sim.science.guidance.score import table
    from hopper_sim.science.guidance.trials import bearing_goals, guidance_trial

    cfg = {**load_config(), "bearings": 2, "duration_s": 6.0}
    seed = 4242
    out = tmp_path / "check"
    store = run_check(out, tmp_path / "runs", "L", cfg, (1.0, 1.0), {}, {}, [200.0], [seed])
    assert (out / "trials.jsonl").is_file() and not list(out.glob("*/metadata.yaml"))
    goals = bearing_goals((1.0, 1.0), 2)
    near = tuple(cfg["near_m"])
    from hopper_sim.common.seeds import trial_seed

    s = trial_seed(200.0, seed)
    body = load_robot_params()
    for arm, which in (("feedback:0", [0]), ("feedback:1", [1]), ("control", [0, 1])):
        graph = store.rows[("L", arm, 200.0, s)]
        core = guidance_trial(body, arm.split(":")[0], 200.0, s, goals, which, 6.0, {}, near)
        for j in map(str, which):
            for k in ("mean_m", "min_m", "final_m", "min_time_s"):
                assert graph["goals"][j][k] == pytest.approx(core["goals"][j][k], abs=1e-9), (
                    arm,
                    j,
                    k,
                )
    tab = table(store.rows, "L", cfg, [200.0], [s])
    assert {r["goal"] for r in tab} == {0, 1, "all"}
