"""The calibration run: CMA-ES over the body values the paper does not give, each
candidate scored by Sec. 3.2's statements (``statements``) robustly, one resumable run of
one reading of the paper into a directory.

Writes to its ``out``: ``evaluations.csv`` (every candidate and its figures, appended as
it goes), ``cma_state.pkl`` (the optimiser after each generation: ``resume`` goes on from
it); with 0 generations the start alone is scored and every probe run goes to
``probes.csv``.
"""

from __future__ import annotations

import csv
import pickle
from concurrent.futures import as_completed
from dataclasses import asdict
from pathlib import Path

import yaml
from tqdm import tqdm

from hopper_sim.body.robot_params import RobotParams
from hopper_sim.common.cells import write_rows
from hopper_sim.common.param_spec import ParameterError
from hopper_sim.launch.workers import worker_pool
from hopper_sim.science.box import Box, save_state
from hopper_sim.science.calibration.body import body, variant
from hopper_sim.science.calibration.report import write_probes
from hopper_sim.science.calibration.statements import figures, probe, run_duration_s, run_list
from hopper_sim.science.calibration.statements import score as penalties

CSV_HEAD = ["reading", "seed", "generation", "candidate"]
CSV_TAIL = ["foot_linear_density_kg_per_m", "total", "attractors_worst", "neighbours",
            "worst_variant", "slow_speed_mm_s", "slow_speed_min_mm_s", "slow_speed_max_mm_s",
            "slow_sigma_theta_rad", "slow_turn_deg_s", "slow_tip_z_over_xy",
            "slow_turn_radius_m", "fast_speed_mm_s", "fast_speed_min_mm_s",
            "fast_speed_max_mm_s", "fast_sigma_theta_rad", "fast_turn_deg_s",
            "fast_tip_z_over_xy", "fast_turn_radius_m", "note"]  # fmt: skip
INVALID_SCORE = 100.0  # a body the model refuses (e.g. no mass left for the foot)


def evaluate(pool, base, fixed, cands: list[dict], cfg: dict, bar, probes_out=None) -> list[dict]:
    """Run every probe of every candidate (searched values) on ``pool``; one row (figures,
    penalties) each. ``probes_out``: a list that receives every probe run (candidate,
    variant, figures)."""
    bodies: dict[int, RobotParams] = {}
    rows: list[dict] = [{} for _ in cands]
    for i, x in enumerate(cands):
        try:
            bodies[i] = body(base, fixed, x)
        except ParameterError as e:
            rows[i] = {"total": INVALID_SCORE, "note": f"invalid body: {e}"}
    futs = {}
    for i, p in bodies.items():
        for name, w in run_list(cfg):
            pv, angle = variant(p, cfg["perturbations"][name])
            futs[pool.submit(probe, pv, w, run_duration_s(cfg, w), angle)] = (i, name, w)
    runs: dict[int, dict] = {i: {} for i in bodies}
    for fut in as_completed(futs):
        i, name, w = futs[fut]
        runs[i][(name, w)] = fut.result()
        bar.update(1)
    if probes_out is not None:
        for i, by_run in runs.items():
            for (name, _w), pr in sorted(by_run.items(), key=lambda kv: (kv[0][1], kv[0][0])):
                probes_out.append({"candidate": i, "variant": name, **asdict(pr)})
    for i, p in bodies.items():
        rows[i] = {**penalties(runs[i], cfg), **figures(runs[i], cfg), "note": ""}
        rows[i]["foot_linear_density_kg_per_m"] = p.foot_linear_density_kg_per_m
    return rows


class Calibration:
    """One resumable CMA-ES run of one reading, writing into ``out``."""

    def __init__(self, cfg: dict, base: RobotParams, reading: str, out: Path, seed: int,
                 start: dict | None = None):  # fmt: skip
        """``cfg``: the calibration config; ``base``: the robot it starts from; ``reading``:
        one of the config's readings (ParameterError otherwise); ``seed``: the optimiser's;
        ``start``: searched values to start from (default: the config's ``start``)."""
        if reading not in cfg["readings"]:
            raise ParameterError(f"--reading must be one of {', '.join(cfg['readings'])}")
        self.cfg, self.base, self.reading, self.out, self.seed = cfg, base, reading, out, seed
        self.fixed = dict(cfg["readings"][reading])
        self.space = Box.of(cfg["search"], self.fixed)
        self.state_path, self.csv_path = out / "cma_state.pkl", out / "evaluations.csv"
        self.columns = CSV_HEAD + self.space.names + CSV_TAIL
        self.generation = 0
        self.start = {k: float((start or cfg["start"])[k]) for k in self.space.names}
        # a start may lie outside the box: the optimiser starts from its nearest point
        self.cma = self.space.optimiser(self.start, cfg["optimizer"], seed)

    def open(self, resume: bool) -> None:
        """Go on from ``out``'s state (``resume``), or refuse an ``out`` that holds a run."""
        if resume:
            self.resume()
        elif self.csv_path.exists():
            raise ParameterError(f"{self.csv_path} exists: pass --resume or another --out")

    def resume(self) -> None:
        try:
            with open(self.state_path, "rb") as f:
                state = pickle.load(f)
            same = state["reading"] == self.reading and state["seed"] == self.seed
        except OSError:
            raise
        except Exception as e:  # a damaged state file: unpickling can raise almost anything
            msg = f"{self.state_path}: not a calibration state ({type(e).__name__})"
            raise ParameterError(msg) from None
        if not same:
            raise ParameterError(
                f"{self.state_path} is a run of reading '{state['reading']}' seed "
                f"{state['seed']}: resume it with those"
            )
        if self.csv_path.exists():
            with open(self.csv_path, newline="") as f:
                header = next(csv.reader(f), [])
            if header != self.columns:
                raise ParameterError(
                    f"{self.csv_path} has other columns than this calibration writes "
                    "(another version or configuration): start a new --out"
                )
        self.cma, self.generation = state["cma"], state["generation"]

    def run(self, generations: int, jobs: int) -> int:
        """``generations`` CMA-ES generations in all (resumed ones count); 0: score the
        start alone (how a given body fares under this reading), on ``jobs`` worker
        processes. Returns the number of bodies evaluated."""
        if generations == 0:
            probes: list[dict] = []
            with worker_pool(jobs) as pool, tqdm(desc="evaluation", unit="run") as bar:
                rows = evaluate(pool, self.base, self.fixed, [self.start], self.cfg, bar, probes)
            self._append([self.start], rows)
            write_probes(probes, self.out / "probes.csv")
            return 1
        per_gen = self.cma.population_size * len(run_list(self.cfg))
        todo = max(0, generations - self.generation)
        bodies = todo * self.cma.population_size
        bar = tqdm(total=todo * per_gen, desc=f"calibration {self.reading}", unit="run")
        with worker_pool(jobs) as pool, bar:
            while self.generation < generations:
                us = [self.cma.ask() for _ in range(self.cma.population_size)]
                cands = [self.space.values(u) for u in us]
                rows = evaluate(pool, self.base, self.fixed, cands, self.cfg, bar)
                self.cma.tell([(u, r["total"]) for u, r in zip(us, rows, strict=True)])
                self._append(cands, rows)
                self.generation += 1
                self._save_state()
        return bodies

    def _append(self, cands: list[dict], rows: list[dict]) -> None:
        head = {"reading": self.reading, "seed": self.seed, "generation": self.generation}
        out = [{**head, "candidate": i, **x, **r}
               for i, (x, r) in enumerate(zip(cands, rows, strict=True))]  # fmt: skip
        write_rows(self.csv_path, out, self.columns, extra="ignore", append=True)

    def _save_state(self) -> None:
        save_state(
            self.state_path,
            {"cma": self.cma, "generation": self.generation, "reading": self.reading,
             "seed": self.seed},
        )  # fmt: skip


def load_start(path: Path) -> dict:
    """The searched values to start from (a best.yaml or a plain mapping); ParameterError
    if the file cannot be read, is not YAML or holds no mapping."""
    try:
        doc = yaml.safe_load(path.read_bytes().decode())
    except OSError as e:
        raise ParameterError(f"{path}: cannot be read: {e.strerror}") from None
    except (ValueError, yaml.YAMLError):  # ValueError: not UTF-8
        raise ParameterError(f"{path}: not valid YAML") from None
    start = doc.get("search_values", doc) if isinstance(doc, dict) else None
    if not isinstance(start, dict):
        raise ParameterError(f"{path}: not a mapping of searched values")
    return start
