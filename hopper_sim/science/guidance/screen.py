"""Bodies over the guidance box: the screen (the body statements of ``statements``, ~20 s
of one core a body) and the map (a guidance measurement on the screened bodies, the
feedback's advantage over its control), both resumable in one directory.

The points are a scrambled Sobol sequence over ``config/guidance.yaml``'s ``box`` (seed
0): the first N are the same N bodies in every run, so a larger N extends a screen.
"""

from __future__ import annotations

from scipy.stats import qmc

from hopper_sim.body.robot_params import RobotParams
from hopper_sim.common.param_spec import ParameterError
from hopper_sim.science.box import Box
from hopper_sim.science.goal.candidates import candidate_body, candidate_id
from hopper_sim.science.goal.store import TrialStore, run_tasks
from hopper_sim.science.guidance.statements import screen_task, wander_task

SOBOL_SEED = 0


def box_points(cfg: dict, n: int) -> list[dict]:
    """The first ``n`` points of the box's Sobol sequence, as searched values."""
    box = Box.of(cfg["box"])
    m = max(0, (n - 1).bit_length())  # whole powers of 2 keep the sequence's balance
    u = qmc.Sobol(len(box.names), scramble=True, seed=SOBOL_SEED).random_base2(m)[:n]
    return [box.values(p) for p in u]


def bodies(base: RobotParams, points: list[dict]) -> dict[str, tuple[dict, RobotParams]]:
    """``{candidate id: (values, body)}`` of the points the model accepts."""
    out = {}
    for x in points:
        try:
            out[candidate_id(x)] = (x, candidate_body(base, x))
        except (ParameterError, ValueError):  # a body the model refuses: not screened
            continue
    return out


def screen(pool, store: TrialStore, found: dict, cfg: dict, asm: dict, progress=None) -> list:
    """Each body's statements (``statements.screen_task``), stored as they end; the rows
    (index, id, values, figures) in the points' order."""
    tasks = {
        (c, "screen", None, None): (screen_task, (p, cfg, asm)) for c, (_x, p) in found.items()
    }
    run_tasks(pool, tasks, store, progress)
    rows = []
    for i, (c, (x, _p)) in enumerate(found.items()):
        r = store.rows[(c, "screen", None, None)]
        figures = {k: v for k, v in r.items() if k not in ("cid", "kind", "sigma", "seed")}
        rows.append({"index": i, "cid": c, **x, **figures})
    cols = dict.fromkeys(k for r in rows for k in r)  # a refused body has only "error"
    return [{k: r.get(k, "") for k in cols} for r in rows]


def passing(rows: list[dict]) -> list[dict]:
    """The screened rows whose both body statements hold."""
    return [r for r in rows if r.get("slow_wander_holds") and r.get("fast_straight_holds")]


def closest(rows: list[dict], cfg: dict, n: int) -> list[dict]:
    """The ``n`` rows nearest to passing: the sum of the three figures' shortfalls, each
    as a fraction of its threshold in [0, 1] (0: it holds), smallest first; a refused
    body last."""
    st = cfg["statements"]
    sw, fs = st["slow_wander"], st["fast_straight"]

    def shortfall(r: dict) -> float:
        if r.get("error"):
            return float("inf")
        parts = (1 - r["slow_spread_deg"] / sw["spread_min_deg"],
                 1 - r["slow_both_ways_share"] / sw["both_ways_min_share"],
                 1 - min(r["fast_radius_m"], 1e3) / fs["radius_min_m"])  # fmt: skip
        return sum(min(1.0, max(0.0, x)) for x in parts)

    return sorted(rows, key=shortfall)[:n]


def wander(pool, store: TrialStore, found: dict, cfg: dict, asm: dict, gains, progress=None):
    """Fig. 8a's wander (``statements.wander_task``) of each body of ``found`` at each
    noise gain of ``gains`` (Eq. 12's unit, ``asm_node.yaml`` ``noise_gain``): past the
    edges of Fig. 8's band, whether more noise in omega makes any body's heading wander.
    The rows: a body and gain each, its id, the gain and the statement's figures."""
    tasks = {(c, f"wander_g{g:g}", None, None): (wander_task, (p, cfg, {**asm, "noise_gain": g}))
             for c, (_x, p) in found.items() for g in gains}  # fmt: skip
    run_tasks(pool, tasks, store, progress)
    rows = []
    for c in found:
        for g in gains:
            r = store.rows[(c, f"wander_g{g:g}", None, None)]
            keep = {k: v for k, v in r.items() if k not in ("cid", "kind", "sigma", "seed")}
            rows.append({"cid": c, "noise_gain": g, **keep})
    return rows
