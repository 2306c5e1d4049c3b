"""A guidance measurement through the node graph: each trial a composed graph of its own
(the simulator, the ASM and the recorder over ROS 2, recording a bag), run by the
campaign (``launch.campaign``, resumable by digest), each bag read back and scored as the
core loop's trials are (``trials.approach``), into the same store rows and tables.

This is how the held-out check runs (``config/guidance.yaml`` ``trials: check``): the
graph's trials are the core loop's bit for bit (tests/graph/test_goal_approach.py), so
its figures can be set beside the tuning ones, while nothing of the check is run by the
core loop.
"""

from __future__ import annotations

from pathlib import Path

from hopper_sim.analysis.trials import load_trial
from hopper_sim.common.contract import Composition
from hopper_sim.common.seeds import trial_seed
from hopper_sim.launch.campaign import Job, run_campaign
from hopper_sim.launch.overrides import lean_overrides
from hopper_sim.science.goal.evaluate import control_asm
from hopper_sim.science.goal.store import TrialStore
from hopper_sim.science.guidance.run import kind
from hopper_sim.science.guidance.trials import Arm, approach, bearing_goals


def _job(name: str, sim: dict, asm: dict, labels: dict) -> Job:
    over = {role: dict(v) for role, v in lean_overrides().items()}
    over.setdefault("sim", {}).update(sim)
    over.setdefault("asm", {}).update(asm)
    return Job(name, "asm", over, labels, Composition.COMPOSED)


def check_jobs(cfg: dict, goal_m, asm: dict, sim: dict, sigmas, trials) -> list[Job]:
    """Per sigma and trial number: the feedback towards each bearing's goal and the
    control once (A held at k / d0), with the setting's ``sim`` and ``asm`` overrides;
    trial-major, so a stopped check has every sigma equally far along."""
    goals = bearing_goals(goal_m, int(cfg["bearings"]))
    dur = {"duration_s": float(cfg["duration_s"])}
    jobs = []
    for t in trials:
        for s in sigmas:
            noise = {**asm, "sigma": float(s), "seed": trial_seed(float(s), int(t))}
            labels = {"trial": str(t), "sigma": f"{s:g}"}
            for j, g in enumerate(goals):
                at = {**sim, **dur, "goal_x_m": g[0], "goal_y_m": g[1]}
                jobs.append(
                    _job(f"sigma{s:g}_trial{t}_goal{j}", at, noise, {**labels, "goal": str(j)})
                )
            ctl = control_asm(noise, goals[0])
            at = {**sim, **dur, "goal_x_m": goals[0][0], "goal_y_m": goals[0][1]}
            jobs.append(
                _job(f"sigma{s:g}_trial{t}_control", at, ctl, {**labels, "goal": "control"})
            )
    return jobs


def scored(run_dir: Path, goals: list, which: list[int], near_m, duration_s: float) -> dict:
    """A finished trial's bag read back: the per-goal figures of ``trials.approach`` from
    its recorded pose of J (``/hopper/pose``, one a control period), the poses of the
    periods before ``duration_s`` (the core loop's: the reading at the end is answered by
    no period)."""
    import numpy as np

    tr = load_trial(run_dir)
    t, xy = np.asarray(tr.t_pose), np.asarray(tr.xy)
    keep = t < duration_s - 1e-9
    t, xy = t[keep], xy[keep]
    return {
        "switches": tr.metrics.switches,
        "goals": {str(j): approach(t, xy, goals[j], near_m) for j in which},
    }


def run_check(out: Path, runs: Path, label: str, cfg: dict, goal_m, asm: dict, sim: dict,
              sigmas, trials, jobs: int = 2, on_done=None) -> TrialStore:  # fmt: skip
    """Every check trial not complete in ``runs`` yet, through the graph (a run directory
    and bag each, ~1.7 MB a 250 s lean trial: kept apart from the results); each finished
    bag scored into ``out/trials.jsonl`` under ``label`` (the rows ``score.table``
    reads)."""
    goals = bearing_goals(goal_m, int(cfg["bearings"]))
    todo = check_jobs(cfg, goal_m, asm, sim, sigmas, trials)
    run_campaign(todo, runs, jobs, on_done=on_done)
    out.mkdir(parents=True, exist_ok=True)
    store = TrialStore(out / "trials.jsonl")
    for job in todo:
        s, t = float(job.labels["sigma"]), int(job.labels["trial"])
        g = job.labels["goal"]
        arm = Arm.CONTROL if g == "control" else Arm.FEEDBACK
        key = (label, kind(arm) if arm is Arm.CONTROL else kind(arm, int(g)), s, trial_seed(s, t))
        if key not in store.rows:
            which = list(range(len(goals))) if arm is Arm.CONTROL else [int(g)]
            store.put({"cid": key[0], "kind": key[1], "sigma": s, "seed": key[3],
                       **scored(runs / job.name, goals, which, tuple(cfg["near_m"]),
                              float(cfg["duration_s"]))})  # fmt: skip
    return store
