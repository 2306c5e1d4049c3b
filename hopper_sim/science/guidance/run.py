"""A guidance measurement's tasks and where they land: every trial of both arms of one
setting as a task, each kept as it ends in ``OUT/trials.jsonl`` (``goal.store``), so a
stopped measurement resumes re-running nothing.

Cost, measured here: a 250 s trial is ~7.2 s of one core; a setting at one sigma with
``B`` bearings and ``S`` seeds is ``S * (B + 1)`` trials (the control runs once a seed),
so 8 bearings, 8 seeds and the paper's four sigmas are 288 trials, ~17 min on 2 cores.
"""

from __future__ import annotations

from hopper_sim.body.robot_params import RobotParams
from hopper_sim.common.seeds import trial_seed
from hopper_sim.science.goal.store import TrialStore, run_tasks
from hopper_sim.science.guidance.trials import Arm, bearing_goals, guidance_trial


def kind(arm: Arm, j: int | None = None) -> str:
    """A stored task's kind: ``control``, or ``feedback:J`` for the goal of bearing J."""
    return arm.value if j is None else f"{arm.value}:{j}"


def tasks(label: str, body: RobotParams, goal_m, asm: dict, cfg: dict, sigmas, trials,
          arms=tuple(Arm)) -> dict[tuple, tuple]:  # fmt: skip
    """The trials of setting ``label`` (``body``, the paper's goal ``goal_m`` (m), ASM
    overrides ``asm``): per sigma of ``sigmas`` and trial number of ``trials``, the
    feedback towards each bearing's goal and the control once (``arms``: which)."""
    goals = bearing_goals(goal_m, int(cfg["bearings"]))
    every = list(range(len(goals)))
    dur, near = float(cfg["duration_s"]), tuple(cfg["near_m"])
    out = {}
    for s in sigmas:
        for t in trials:
            seed = trial_seed(float(s), int(t))
            if Arm.FEEDBACK in arms:
                for j in every:
                    args = (body, Arm.FEEDBACK.value, s, seed, goals, [j], dur, asm, near)
                    out[(label, kind(Arm.FEEDBACK, j), float(s), seed)] = (guidance_trial, args)
            if Arm.CONTROL in arms:
                args = (body, Arm.CONTROL.value, s, seed, goals, every, dur, asm, near)
                out[(label, kind(Arm.CONTROL), float(s), seed)] = (guidance_trial, args)
    return out


def measure(pool, store: TrialStore, label: str, body: RobotParams, goal_m, asm: dict,
            cfg: dict, sigmas, trials, progress=None) -> None:  # fmt: skip
    """Run what ``store`` does not hold yet of setting ``label``'s trials on ``pool``."""
    run_tasks(pool, tasks(label, body, goal_m, asm, cfg, sigmas, trials), store, progress)
