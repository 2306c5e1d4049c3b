"""The guided body's search, in two stages, resumable in one directory.

1. **Bodies** (seconds a body): CMA-ES over ``config/guidance.yaml``'s ``box`` on what a
   body must show before its goal approach is worth scoring: Sec. 3.2's statements under
   the goal search's gate (``config/goal_search.yaml`` ``statements``: barely moving at
   10 rad/s, slow and fast attractors, ``goal.evaluate.statements_task``), and a run and
   tumble: the slow gait turning (``statements.slow_turns``) and the fast gait straight
   (``statements.fast_straight``), a fast run's speed a bonus.
2. **Guidance** (minutes a body): both arms on the best bodies that pass, the feedback's
   advantage over its control on all goals (``sweeps.measure_many``).

Every body lands in ``OUT/bodies.jsonl`` as it ends, every trial in ``OUT/trials.jsonl``;
``OUT/state.pkl`` holds the optimiser (a generation is asked and kept before it runs, so a
stop loses at most the running tasks). ``OUT/screen.csv`` lists the bodies and
``OUT/map.csv`` the measured ones: ``hopper-goal-search export --out OUT --which CID``
writes a body as the graph runs it.
"""

from __future__ import annotations

import functools
import json
import math
import pickle
from pathlib import Path

import numpy as np

from hopper_sim.body.robot_params import RobotParams
from hopper_sim.science.box import Box, save_state
from hopper_sim.science.calibration.statements import load_config as calibration_config
from hopper_sim.science.goal.candidates import candidate_id
from hopper_sim.science.goal.candidates import load_config as goal_search_config
from hopper_sim.science.goal.evaluate import statements_task
from hopper_sim.science.goal.store import TrialStore, run_tasks
from hopper_sim.science.guidance.screen import bodies
from hopper_sim.science.guidance.statements import fast_straight, slow_turns

REFUSED = 100.0  # the cost of a body the model refuses or that cannot stand


@functools.cache  # read once a process: every row's cost and pass ask it
def slow_rate_min_deg_s() -> float:
    """The slow gait's least turn rate (deg/s): the calibration's ``slow_min_turn_rad_s``
    (config/calibration.yaml, from Fig. 8a's arrows)."""
    return math.degrees(calibration_config()["targets"]["slow_min_turn_rad_s"])


def body_task(params: RobotParams, gate_cfg: dict, cfg: dict, asm: dict) -> dict:
    """Stage 1 on one body (a worker task, ~5 s of one core): Sec. 3.2's statements
    penalty (``gate_cfg``: the goal search's config), the slow gait's turning and the
    fast gait's straightness."""
    st = cfg["statements"]
    return {**statements_task(params, gate_cfg),
            **slow_turns(params, st["slow_turns"], asm, slow_rate_min_deg_s()),
            **fast_straight(params, st["fast_straight"], asm)}  # fmt: skip


def passes(r: dict, cfg: dict, gate: float) -> bool:
    """Whether a body's stage-1 row holds all three: statements within ``gate``, the
    slow gait turning, the fast gait straight (and, where the config's
    ``slow_speed_max_mm_s`` is set, the slow gait no faster than it)."""
    radius_min = cfg["statements"]["fast_straight"]["radius_min_m"]
    still = cfg["search"].get("slow_speed_max_mm_s")
    return (not r.get("error") and r["statements"] <= gate
            and abs(r["slow_rate_deg_s"]) >= slow_rate_min_deg_s()
            and r["fast_radius_m"] >= radius_min
            and (still is None or r["slow_speed_mm_s"] <= still))  # fmt: skip


def cost(r: dict, cfg: dict, gate: float) -> float:
    """Stage 1's cost of a body row (minimised): the statements' excess over ``gate``,
    the shortfalls of the slow gait's turning and the fast gait's straightness (each a
    fraction of its threshold, weighted; the slow gait's excess speed over
    ``slow_speed_max_mm_s`` too, where set), less a bonus up to
    ``bonus`` for the fast run's speed (up to ``speed_full_mm_s``: a run that covers the
    start distance within a trial), plus the statements within the gate, weighted (of
    two passing bodies, the one nearer Sec. 3.2's words costs less)."""
    if r.get("error"):
        return REFUSED
    s = cfg["search"]
    radius_min = cfg["statements"]["fast_straight"]["radius_min_m"]
    excess = max(0.0, r["statements"] - gate)
    short = max(0.0, 1.0 - min(r["fast_radius_m"], 1e3) / radius_min)
    short += max(0.0, 1.0 - abs(r["slow_rate_deg_s"]) / slow_rate_min_deg_s())
    if s.get("slow_speed_max_mm_s") is not None:  # a slow gait nearly still, where asked
        short += max(0.0, r["slow_speed_mm_s"] / s["slow_speed_max_mm_s"] - 1.0)
    bonus = s["bonus"] * min(1.0, r["fast_speed_mm_s"] / s["speed_full_mm_s"])
    within = s["statements_weight"] * min(r["statements"], gate) / gate  # nearer Sec. 3.2
    return excess + s["straight_weight"] * short - bonus + within


class BodySearch:
    """Stage 1: one resumable CMA-ES over ``cfg['box']`` (unit cube) in ``out``."""

    def __init__(self, cfg: dict, base: RobotParams, asm: dict, out: Path):
        """``cfg``: the guidance config; ``base``: the robot it varies; ``asm``: the ASM
        overrides of the setting (the fast attractor the straightness holds)."""
        self.cfg, self.base, self.asm, self.out = cfg, base, asm, out
        self.gate_cfg = goal_search_config()
        self.gate = float(self.gate_cfg["statements"]["gate"])
        s = cfg["search"]
        self.box = Box.of(cfg["box"])
        self.state_path = out / "state.pkl"
        self.store = TrialStore(out / "bodies.jsonl")
        self.cma = self.box.optimiser(s["start"], s["optimizer"], int(s["seed"]))
        self.generation, self.pending = 0, None
        if self.state_path.exists():
            with open(self.state_path, "rb") as f:
                st = pickle.load(f)
            self.cma, self.generation, self.pending = st["cma"], st["generation"], st["pending"]

    def _save(self) -> None:
        state = {"cma": self.cma, "generation": self.generation, "pending": self.pending}
        save_state(self.state_path, state)

    def bodies_of(self, rows: list[dict]) -> dict[str, tuple[dict, RobotParams]]:
        """``{cid: (values, body)}`` of ``rows`` (``rows()``'s): their bodies to run."""
        return bodies(self.base, [{k: r[k] for k in self.box.names} for r in rows])

    def rows(self) -> list[dict]:
        """Every body evaluated, in the order asked: its values, figures and cost."""
        path, out = self.out / "candidates.jsonl", []
        asked = [json.loads(x) for x in path.read_text().splitlines()] if path.exists() else []
        for x in asked:
            r = self.store.rows.get((x["cid"], "body", None, None))
            if r is not None:
                figs = {k: v for k, v in r.items() if k not in ("cid", "kind", "sigma", "seed")}
                out.append({**x, **figs, "cost": cost(r, self.cfg, self.gate),
                            "passes": passes(r, self.cfg, self.gate)})  # fmt: skip
        cols = dict.fromkeys(k for r in out for k in r)  # a refused body has only "error"
        return [{k: r.get(k, "") for k in cols} for r in out]

    def run(self, generations: int, pool, log=print) -> None:
        """Generations up to ``generations`` in all, their tasks on ``pool``."""
        while self.generation < generations:
            if self.pending is None:
                self.pending = [self.cma.ask() for _ in range(self.cma.population_size)]
                self._save()
                self._write_asked()
            xs = [self.box.values(u) for u in self.pending]
            found = bodies(self.base, xs)
            tasks = {(c, "body", None, None): (body_task, (p, self.gate_cfg, self.cfg, self.asm))
                     for c, (_x, p) in found.items()}  # fmt: skip
            run_tasks(pool, tasks, self.store)
            got = [self.store.rows.get((candidate_id(x), "body", None, None), {"error": 1})
                   for x in xs]  # fmt: skip
            costs = [cost(r, self.cfg, self.gate) for r in got]
            self.cma.tell(list(zip(self.pending, costs, strict=True)))
            n_ok = sum(passes(r, self.cfg, self.gate) for r in got)
            log(f"generation {self.generation}: best cost {min(costs):.3f}, {n_ok} of "
                f"{len(xs)} pass")  # fmt: skip
            self.generation, self.pending = self.generation + 1, None
            self._save()

    def _write_asked(self) -> None:
        with open(self.out / "candidates.jsonl", "a") as f:
            for u in self.pending:
                x = self.box.values(u)
                f.write(json.dumps({"generation": self.generation, "cid": candidate_id(x), **x}))
                f.write("\n")


def chosen(rows: list[dict], top: int, box: Box, apart: float) -> list[dict]:
    """The ``top`` passing bodies of lowest cost, each at least ``apart`` (unit-cube
    length) from those chosen before it: different bodies, not one body's neighbours."""
    out = []
    for r in sorted((r for r in rows if r["passes"]), key=lambda r: r["cost"]):
        u = box.unit(r)
        if all(np.linalg.norm(u - box.unit(c)) >= apart for c in out):
            out.append(r)
    return out[:top]
