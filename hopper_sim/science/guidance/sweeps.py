"""Guidance measured over many settings at once: bodies of the box (the map), values of
k (the k x sigma plane); their all-goals rows; and the gaits near a well.

Every setting's trials go to the pool as one task list, so the workers never wait for a
setting's last trials before the next starts.
"""

from __future__ import annotations

import math

import numpy as np

from hopper_sim.common.seeds import trial_seed
from hopper_sim.science.goal.store import TrialStore, run_tasks
from hopper_sim.science.guidance.run import tasks
from hopper_sim.science.guidance.score import ALL, table


def measure_many(pool, store: TrialStore, settings: dict, goal_m, cfg: dict, sigmas, trials,
                 progress=None) -> None:  # fmt: skip
    """Both arms of every setting ``label -> (body, asm overrides)`` not stored yet."""
    todo = {}
    for label, (body, asm) in settings.items():
        todo.update(tasks(label, body, goal_m, asm, cfg, sigmas, trials))
    run_tasks(pool, todo, store, progress)


def all_goals_rows(store_rows: dict, label: str, cfg: dict, sigmas, trials) -> list[dict]:
    """``score.table``'s rows over all goals of setting ``label``, one per sigma."""
    out = []
    for s in sigmas:
        seeds = [trial_seed(s, t) for t in trials]
        out += [r for r in table(store_rows, label, cfg, [s], seeds) if r["goal"] == ALL]
    return out


def bodies_rows(store_rows: dict, bodies: list[dict], what, cfg: dict, sigmas, trials) -> list:
    """Each body row of ``bodies`` (its ``cid`` the setting's label) joined with its
    all-goals rows, each said as a line (``what(body)``: how the line names it)."""
    out = []
    for b in bodies:
        for t in all_goals_rows(store_rows, b["cid"], cfg, sigmas, trials):
            out.append({**b, **t})
            print(advantage_line(what(b), t), flush=True)
    return out


def advantage_line(what: str, r: dict) -> str:
    """One all-goals row as a line: the advantage and both arms' average distance."""
    return (f"{what}, sigma {r['sigma']:g}: advantage {r['advantage_m']:+.3f} +- "
            f"{r['advantage_se_m']:.3f} m, feedback {r['feedback_avg_m']:.3f}, control "
            f"{r['control_avg_m']:.3f}")  # fmt: skip


def first_well_spread(asm_config, sigma: float, d_m: float = math.sqrt(2.0)) -> tuple:
    """The ASM alone at distance ``d_m`` for 250 s (``asm_config``: an ``AsmConfig`` of
    noise ``sigma``): omega's mean and standard deviation (rad/s) while in the first
    well (below the mean of the first two attractors)."""
    from hopper_asm.asm import Asm

    a = Asm(asm_config, rng=1)
    w = np.array([a.step(d_m).omega_rad_s for _ in range(round(250.0 / asm_config.dt_s))])
    w = w[w < float(np.mean(asm_config.attractors_rad_s[:2]))]
    return float(w.mean()), float(w.std())
