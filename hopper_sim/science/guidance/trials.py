"""The trials of a guidance measurement: the goals all around the start, the two arms
(the distance feedback and its control) and what a trial gives against each goal.

Both arms run the core loop (``goal.trial.asm_trial``: the graph's trials bit for bit) on
one setting (body, ASM values) and the same noise seeds:

- ``feedback``: the ASM as configured (asm_node.yaml's activity, the paper's A = k/d), one
  trial a goal;
- ``control``: the same ASM and noise with ``activity: constant``, A held at k / d0, d0
  the goals' distance from the start (0, 0) (Sec. 4.1: k / |(1, 1)| = 0.707 by default):
  no sensing. Its path does not depend on the goal (nothing it senses enters its command,
  and its A is the same for every goal: tested bit for bit), so one trial a seed is
  scored against every goal. (The first reading's k/d, ``constant_a: 0``, would not do
  here: J starts a few mm off the origin, so that A differs by goal in its fourth digit.)
"""

from __future__ import annotations

import enum
import math

import numpy as np

from hopper_sim.body.robot_params import RobotParams
from hopper_sim.science.goal.evaluate import control_asm
from hopper_sim.science.goal.trial import asm_trial


class Arm(enum.Enum):
    """The two arms of a guidance measurement."""

    FEEDBACK = "feedback"
    CONTROL = "control"


def bearing_goals(goal_m: tuple[float, float], n: int) -> list[tuple[float, float]]:
    """``goal_m`` (m) turned about the start by 360/n deg steps, counter-clockwise: ``n``
    goals at its distance, the first ``goal_m`` itself."""
    out = []
    for j in range(n):
        c, s = math.cos(2 * math.pi * j / n), math.sin(2 * math.pi * j / n)
        out.append((c * goal_m[0] - s * goal_m[1], s * goal_m[0] + c * goal_m[1]))
    return out


def goal_bearing_deg(goal_m: tuple[float, float]) -> float:
    """The goal's direction from the start, deg counter-clockwise from +x, in [0, 360)."""
    return math.degrees(math.atan2(goal_m[1], goal_m[0])) % 360.0


def approach(t_s: np.ndarray, xy_m: np.ndarray, goal_m, near_m) -> dict:
    """One trial's figures against one goal from J's path (one point a control period):
    mean, minimum and final distance (m), the time of the minimum (s), and for each
    ``near_m`` distance the time it first comes that close (s; None: never)."""
    d = np.hypot(xy_m[:, 0] - goal_m[0], xy_m[:, 1] - goal_m[1])
    out = {
        "mean_m": float(d.mean()),
        "min_m": float(d.min()),
        "final_m": float(d[-1]),
        "min_time_s": float(t_s[int(np.argmin(d))]),
    }
    for r in near_m:
        hit = np.flatnonzero(d <= r)
        out[f"first_{r:g}_s"] = float(t_s[hit[0]]) if hit.size else None
    return out


def guidance_trial(
    params: RobotParams, arm: str, sigma: float, seed: int, goals: list, which: list[int],
    duration_s: float, asm: dict, near_m,
) -> dict:  # fmt: skip
    """One trial of ``arm`` at noise ``sigma`` (Eq. 12), noise seed ``seed``, run towards
    ``goals[which[0]]`` and scored against each goal of ``which`` (indices into ``goals``,
    m in the start frame); ``asm``: asm_node.yaml overrides (the control's on top)."""
    over = control_asm(asm, goals[which[0]]) if arm == Arm.CONTROL.value else dict(asm)
    tr = asm_trial(params, sigma, seed, duration_s, goals[which[0]], over, keep_path=True)
    return {
        "switches": tr.row["switches"],
        "unstable": tr.row["unstable"],
        "goals": {str(j): approach(tr.times_s, tr.xy_m, goals[j], near_m) for j in which},
    }
