"""The body identification's CMA-ES: one resumable search over the config's box
(``config/goal_search.yaml`` ``search``, scaled to the unit cube), each generation
evaluated (``evaluate``) on the tuning seeds, in one directory.

Every trial lands in ``OUT/trials.jsonl`` as it ends, every candidate in
``OUT/evaluations.csv``; a resumed search goes on from ``OUT/state.pkl`` re-running
nothing already in trials.jsonl (a generation is asked before it runs and kept, so a stop
mid-generation loses at most the running trials).
"""

from __future__ import annotations

import json
import pickle
from pathlib import Path

from hopper_sim.body.robot_params import RobotParams
from hopper_sim.common.param_spec import ParameterError
from hopper_sim.science.box import Box, save_state
from hopper_sim.science.goal.candidates import candidate_id
from hopper_sim.science.goal.evaluate import evaluate
from hopper_sim.science.goal.store import TrialStore, executor
from hopper_sim.science.goal.tables import append_rows, columns


class Search:
    """One resumable CMA-ES run over ``config['search']`` (scaled to [0, 1]), in ``out``."""

    def __init__(self, cfg: dict, base: RobotParams, out: Path, seed: int):
        """``cfg``: the goal search's config; ``base``: the robot it varies; ``seed``: the
        optimiser's."""
        self.cfg, self.base, self.out, self.seed = cfg, base, out, seed
        self.box = Box.of(cfg["search"])
        self.names = self.box.names
        self.state_path, self.csv_path = out / "state.pkl", out / "evaluations.csv"
        self.store = TrialStore(out / "trials.jsonl")
        self.cma = self.box.optimiser(cfg["start"], cfg["optimizer"], seed)
        self.generation, self.pending = 0, None

    def values(self, u) -> dict:
        """The searched values of a unit-cube point ``u``."""
        return self.box.values(u)

    def write_asked(self) -> None:
        """The pending generation's candidates, id and exact values, into candidates.jsonl
        (what a candidate id of trials.jsonl is before its generation ends)."""
        with open(self.out / "candidates.jsonl", "a") as f:
            for u in self.pending:
                x = self.values(u)
                f.write(json.dumps({"generation": self.generation, "cid": candidate_id(x), **x}))
                f.write("\n")

    def resume(self) -> None:
        with open(self.state_path, "rb") as f:
            st = pickle.load(f)
        if st["seed"] != self.seed or st["names"] != self.names:
            raise ParameterError(
                f"{self.state_path} is another search (seed {st['seed']}, {st['names']})"
            )
        self.cma, self.generation, self.pending = st["cma"], st["generation"], st["pending"]

    def _save(self) -> None:
        save_state(
            self.state_path,
            {"cma": self.cma, "generation": self.generation, "pending": self.pending,
             "seed": self.seed, "names": self.names},
        )  # fmt: skip

    def run(self, generations: int, pool, log=print) -> None:
        """Generations up to ``generations`` in all, their tasks on ``pool``."""

        def progress(kind, n=[0]):  # noqa: B006 - a counter across the run
            n[0] += 1
            if kind == "trial" and n[0] % 8 == 0:
                log(f"  {n[0]} tasks done")

        cols = columns(self.names, self.cfg["sigmas"])
        while self.generation < generations:
            if self.pending is None:  # asked and kept before it runs: a resume asks nothing new
                self.pending = [self.cma.ask() for _ in range(self.cma.population_size)]
                self._save()
                self.write_asked()
            cands = [self.values(u) for u in self.pending]
            rows = evaluate(pool, self.base, self.cfg, cands, self.store, progress=progress)
            self.cma.tell([(u, r["objective"]) for u, r in zip(self.pending, rows, strict=True)])
            append_rows(self.csv_path, cols, rows, self.generation, self.names)
            best = min(rows, key=lambda r: r["objective"])
            log(
                f"generation {self.generation}: best objective "
                f"{best['objective']:.3f} ({best['cid']})"
            )
            self.generation, self.pending = self.generation + 1, None
            self._save()


def search(out: Path, cfg: dict, base: RobotParams, seed: int, generations: int, resume: bool,
           jobs: int, scheduler=None) -> None:  # fmt: skip
    """``hopper-goal-search search``: a new search in ``out`` (refused where one is there)
    or, with ``resume``, the one there, up to ``generations`` in all, optimiser seed
    ``seed``, on ``jobs`` workers (or the Dask ``scheduler``)."""
    s = Search(cfg, base, out, seed)
    if resume:
        s.resume()
    elif s.csv_path.exists():
        raise ParameterError(f"{s.csv_path} exists: pass --resume or another --out")
    out.mkdir(parents=True, exist_ok=True)
    with executor(jobs, scheduler) as pool:
        s.run(generations, pool)
