"""Calibrate the body values the paper does not give against its behaviour statements
(Sec. 3.2), robustly, with CMA-ES.

Each candidate body is run on the physics core at constant omega (10 s after the settle,
the characterization's statistics over t = 5..10 s) at the probe frequencies of
``config/calibration.yaml``. The ASM's attractors (27.5 and 42.5 rad/s) run
``attractor_duration_s`` (default ``duration_s``); from 20 s on, their heading rate is the
long-run one (a line through the heading over t >= 10 s) instead of the 5 s window's. They
are scored under every perturbation of the config (motor mass +-10 %, damping x0.7 /
x1.3, a second start state) and the worst variant counts; their neighbours and the still
band are scored on the nominal body. Penalties are >= 0, 0 where the paper's words hold.

Writes to ``--out``: ``evaluations.csv`` (every candidate and its figures, appended as it
goes), ``cma_state.pkl`` (the optimiser after each generation: ``--resume`` goes on from
it), ``best.yaml`` (robot.yaml values of the best candidate), ``search.png``; with
``--generations 0`` the start alone is scored and every probe run goes to ``probes.csv``.

    python -m hopper_sim.science.calibrate --out results/calibration --generations 15 --seed 1

Arguments: ``--reading`` one of the config's discrete readings; ``--generations`` CMA-ES
generations of ``optimizer.population`` candidates; ``--seed`` the optimiser's seed
(recorded in every row); ``--jobs`` worker processes.
"""

from __future__ import annotations

import csv
import math
import pickle
import sys
import time
from concurrent.futures import as_completed
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np
import yaml
from cmaes import CMA
from tqdm import tqdm

from hopper_sim.analysis.motion import heading_rate_fit
from hopper_sim.body.robot_params import RobotParams, load_robot_params
from hopper_sim.common.cli import OneLineParser, int_in
from hopper_sim.common.contract import ExitCode
from hopper_sim.common.param_spec import ParameterError
from hopper_sim.launch.workers import interruptible, worker_pool
from hopper_sim.science.characterize import run_constant

CONFIG = Path(__file__).resolve().parents[1] / "config" / "calibration.yaml"
PENALTY_CAP = 3.0  # one criterion can cost at most this much (keeps the landscape smooth)
UNSTABLE_PENALTY = 10.0
LONG_RUN_FROM_S = 10.0  # a long run's heading rate is fitted from here on (s)


@dataclass(frozen=True)
class Probe:
    """What one constant-omega run showed: speed (m/s, Eq. 11 per 1 s), heading change
    (rad/s, |net| over 5..10 s), sigma_theta (rad), tip amplitudes (m)."""

    omega_rad_s: float
    unstable: bool
    speed_m_s: float = math.nan
    turn_rad_s: float = math.nan
    sigma_theta_rad: float = math.nan
    amp_xy_m: float = math.nan
    amp_z_m: float = math.nan


CONFIG_SECTIONS = (
    "search",
    "start",
    "readings",
    "probes",
    "duration_s",
    "perturbations",
    "targets",
    "optimizer",
)


def load_config(path: Path | None = None) -> dict:
    """The calibration YAML (ParameterError if it cannot be read or lacks a section)."""
    path = path or CONFIG
    try:
        cfg = yaml.safe_load(Path(path).read_text())
    except OSError as e:
        raise ParameterError(f"calibration file '{path}' cannot be read: {e.strerror}") from None
    except (yaml.YAMLError, UnicodeDecodeError):
        raise ParameterError(f"calibration file '{path}' is not valid YAML") from None
    missing = [k for k in CONFIG_SECTIONS if not isinstance(cfg, dict) or k not in cfg]
    if missing:
        raise ParameterError(f"calibration file '{path}': no '{missing[0]}' section")
    return cfg


def body(base: RobotParams, fixed: dict, x: dict[str, float]) -> RobotParams:
    """The robot of one candidate: ``base`` with the reading's ``fixed`` values and the
    searched ``x``; the motor mass (kg) is turned into the foot's density, M kept."""
    vals = {**fixed, **x}
    motor = vals.pop("motor_mass_kg", None)
    if vals.get("l_o_direction_rad") == "continue":
        vals["l_o_direction_rad"] = sum(math.pi - a for a in base.alpha_p_rad)
    p = base.replace(**vals)
    if motor == "M":  # Table 1's M is the motor alone: the body weighs M + beam + foot
        return p.replace(body_mass_kg=base.body_mass_kg + p.beam_mass_kg + p.foot_mass_kg)
    if motor is not None:
        foot_len = 2 * p.l_b1_m + p.l_b2_m
        p = p.replace(
            foot_linear_density_kg_per_m=(p.body_mass_kg - p.beam_mass_kg - motor) / foot_len
        )
    return p


def variant(p: RobotParams, spec: dict) -> tuple[RobotParams, float]:
    """A perturbed copy of ``p`` (motor mass moved to or from the foot, M kept; damping
    scaled) and the rotor's start angle (rad)."""
    if "motor_scale" in spec:
        foot_len = 2 * p.l_b1_m + p.l_b2_m
        motor = p.motor_mass_kg * spec["motor_scale"]
        p = p.replace(
            foot_linear_density_kg_per_m=(p.body_mass_kg - p.beam_mass_kg - motor) / foot_len
        )
    if "damping_scale" in spec:
        p = p.replace(
            joint_damping_n_m_s_per_rad=p.joint_damping_n_m_s_per_rad * spec["damping_scale"]
        )
    return p, float(spec.get("rotor_start_angle_rad", 0.0))


def probe(params: RobotParams, omega: float, duration_s: float, rotor_angle: float) -> Probe:
    try:
        row = run_constant(params, omega, duration_s, rotor_start_angle_rad=rotor_angle)
    except RuntimeError:  # touched the ground while settling: the body cannot stand
        return Probe(omega, True)
    if row["unstable"]:
        return Probe(omega, True)
    turn = row["heading_rate_rad_s"]  # over the 5..10 s window
    if duration_s >= 2 * LONG_RUN_FROM_S:
        turn = heading_rate_fit(row["times_s"], row["heading_rad"], LONG_RUN_FROM_S)
    return Probe(
        omega,
        False,
        speed_m_s=row["D_m_m"],  # Eq. 11 over 1 s intervals: m per s
        turn_rad_s=abs(turn),
        sigma_theta_rad=row["sigma_theta_rad"],
        amp_xy_m=max(row["amp_x_m"], row["amp_y_m"]),
        amp_z_m=row["amp_z_m"],
    )


def _cap(x: float) -> float:
    return PENALTY_CAP if math.isnan(x) else min(PENALTY_CAP, max(0.0, x))


def still_penalty(p: Probe, tg: dict) -> float:
    if p.unstable:
        return UNSTABLE_PENALTY
    return _cap(p.speed_m_s / tg["still_max_speed_m_s"] - 1.0)


def slow_penalty(p: Probe, tg: dict) -> float:
    """Slow attractor: 1-10 mm/s (log distance, decades), scattered, turning, z-heavy tip."""
    if p.unstable:
        return UNSTABLE_PENALTY
    lo, hi = tg["slow_speed_m_s"]
    v = max(p.speed_m_s, 1e-7)
    return (
        _cap(abs(math.log10(min(max(v, lo), hi) / v)))
        + _cap(1.0 - p.sigma_theta_rad / tg["slow_min_sigma_theta_rad"])
        + _cap(1.0 - p.turn_rad_s / tg["slow_min_turn_rad_s"])
        + _cap(1.0 - p.amp_z_m / p.amp_xy_m)
    )


def fast_penalty(p: Probe, slow_speed_m_s: float, tg: dict) -> float:
    """Fast attractor: >= ratio x the slow speed, straight, an arc of >= the minimum turn
    radius, x/y-heavy tip."""
    if p.unstable:
        return UNSTABLE_PENALTY
    if "fast_min_turn_radius_m" in tg:
        # the path's curvature (turn rate / speed), not the turn rate alone: a slower gait
        # turning as fast walks a tighter arc
        held = tg["fast_min_turn_radius_m"] * p.turn_rad_s / max(p.speed_m_s, 1e-6) - 1.0
    else:  # the earlier target, a turn rate (results/calibration/long_run_turn_rate/)
        held = p.turn_rad_s / tg["fast_max_turn_rad_s"] - 1.0
    return (
        _cap(1.0 - p.speed_m_s / (tg["fast_speed_ratio"] * max(slow_speed_m_s, 1e-4)))
        + _cap(p.sigma_theta_rad / tg["fast_max_sigma_theta_rad"] - 1.0)
        + _cap(held)
        + _cap(1.0 - p.amp_xy_m / p.amp_z_m)
    )


def score(runs: dict[tuple[str, float], Probe], cfg: dict) -> dict[str, float]:
    """Penalties of one candidate from its probe runs keyed (variant, omega)."""
    tg, pr = cfg["targets"], cfg["probes"]
    still_hi, slow, fast = max(pr["still"]), pr["slow"], pr["fast"]
    worst, worst_name = -1.0, ""
    for name in cfg["perturbations"]:
        s = runs[(name, slow)]
        v = still_penalty(runs[(name, still_hi)], tg) + slow_penalty(s, tg)
        v += fast_penalty(runs[(name, fast)], s.speed_m_s, tg)
        if v > worst:
            worst, worst_name = v, name
    nominal_slow = runs[("nominal", slow)].speed_m_s
    around = [still_penalty(runs[("nominal", w)], tg) for w in pr["still"] if w != still_hi]
    around += [slow_penalty(runs[("nominal", w)], tg) for w in pr["slow_neighbours"]]
    around += [fast_penalty(runs[("nominal", w)], nominal_slow, tg) for w in pr["fast_neighbours"]]
    neighbours = 0.5 * float(np.mean(around)) if around else 0.0
    return {
        "total": worst + neighbours,
        "attractors_worst": worst,
        "neighbours": neighbours,
        "worst_variant": worst_name,
    }


def run_list(cfg: dict) -> list[tuple[str, float]]:
    """Every (variant, omega) run a candidate needs."""
    pr = cfg["probes"]
    robust = [max(pr["still"]), pr["slow"], pr["fast"]]
    nominal = [*pr["still"], *pr["slow_neighbours"], *pr["fast_neighbours"]]
    runs = [(v, w) for v in cfg["perturbations"] for w in robust]
    return runs + [("nominal", w) for w in nominal if w not in robust]


def run_duration_s(cfg: dict, omega: float) -> float:
    """Sim seconds of a probe run at ``omega``: the attractors' long runs, else 10 s."""
    pr = cfg["probes"]
    if omega in (pr["slow"], pr["fast"]):
        return float(cfg.get("attractor_duration_s", cfg["duration_s"]))
    return float(cfg["duration_s"])


def figures(runs: dict[tuple[str, float], Probe], cfg: dict) -> dict[str, float]:
    """The nominal attractor figures and the speed range over the variants, for the CSV."""
    out = {}
    for tag in ("slow", "fast"):
        w = cfg["probes"][tag]
        p = runs[("nominal", w)]
        speeds = [runs[(v, w)].speed_m_s * 1e3 for v in cfg["perturbations"]]
        out.update(
            {
                f"{tag}_speed_mm_s": p.speed_m_s * 1e3,
                f"{tag}_sigma_theta_rad": p.sigma_theta_rad,
                f"{tag}_turn_deg_s": math.degrees(p.turn_rad_s),
                f"{tag}_tip_z_over_xy": p.amp_z_m / p.amp_xy_m,
                f"{tag}_speed_min_mm_s": min(speeds, key=_nan_last),
                f"{tag}_speed_max_mm_s": max(speeds, key=_nan_first),
                f"{tag}_turn_radius_m": p.speed_m_s / max(p.turn_rad_s, 1e-9),
            }
        )
    return out


def _nan_last(x: float) -> float:
    return math.inf if math.isnan(x) else x


def _nan_first(x: float) -> float:
    return -math.inf if math.isnan(x) else x


# ---------------------------------------------------------------------- the search
CSV_HEAD = ["reading", "seed", "generation", "candidate"]
CSV_TAIL = [
    "foot_linear_density_kg_per_m",
    "total",
    "attractors_worst",
    "neighbours",
    "worst_variant",
    "slow_speed_mm_s",
    "slow_speed_min_mm_s",
    "slow_speed_max_mm_s",
    "slow_sigma_theta_rad",
    "slow_turn_deg_s",
    "slow_tip_z_over_xy",
    "slow_turn_radius_m",
    "fast_speed_mm_s",
    "fast_speed_min_mm_s",
    "fast_speed_max_mm_s",
    "fast_sigma_theta_rad",
    "fast_turn_deg_s",
    "fast_tip_z_over_xy",
    "fast_turn_radius_m",
    "note",
]
INVALID_SCORE = 100.0  # a body the model refuses (e.g. no mass left for the foot)


@dataclass
class SearchSpace:
    """The searched names and ranges of the config, minus those the reading fixes."""

    names: list[str]
    lo: np.ndarray
    hi: np.ndarray

    @classmethod
    def of(cls, cfg: dict, fixed: dict) -> SearchSpace:
        names = [k for k in cfg["search"] if k not in fixed]
        lo = np.array([cfg["search"][k][0] for k in names], float)
        hi = np.array([cfg["search"][k][1] for k in names], float)
        return cls(names, lo, hi)

    def values(self, u: np.ndarray) -> dict[str, float]:
        return {
            k: float(v) for k, v in zip(self.names, self.lo + u * (self.hi - self.lo), strict=True)
        }

    def unit(self, x: dict[str, float]) -> np.ndarray:
        return (np.array([x[k] for k in self.names]) - self.lo) / (self.hi - self.lo)


def evaluate(pool, base, fixed, cands: list[dict], cfg: dict, bar, probes_out=None) -> list[dict]:
    """Run every probe of every candidate on ``pool``; one row (figures, penalties) each.
    ``probes_out``: a list that receives every probe run (candidate, variant, figures)."""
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
        rows[i] = {**score(runs[i], cfg), **figures(runs[i], cfg), "note": ""}
        rows[i]["foot_linear_density_kg_per_m"] = p.foot_linear_density_kg_per_m
    return rows


class Calibration:
    """One resumable CMA-ES run of one reading, writing into ``out``."""

    def __init__(
        self,
        cfg: dict,
        base: RobotParams,
        reading: str,
        out: Path,
        seed: int,
        start: dict | None = None,
    ):
        """``start``: searched values to start from (default: the config's ``start``)."""
        self.cfg, self.base, self.reading, self.out, self.seed = cfg, base, reading, out, seed
        self.fixed = dict(cfg["readings"][reading])
        self.space = SearchSpace.of(cfg, self.fixed)
        self.state_path, self.csv_path = out / "cma_state.pkl", out / "evaluations.csv"
        self.columns = CSV_HEAD + self.space.names + CSV_TAIL
        self.generation = 0
        opt = cfg["optimizer"]
        self.start = {k: float((start or cfg["start"])[k]) for k in self.space.names}
        start = np.clip(self.space.unit(self.start), 0.0, 1.0)  # a start may lie outside
        self.cma = CMA(
            mean=start,
            sigma=opt["sigma0"],
            bounds=np.array([[0.0, 1.0]] * len(start)),
            seed=seed,
            population_size=opt["population"],
        )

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
        start alone (how a given body fares under this reading). Returns the number of
        bodies evaluated."""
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
        new = not self.csv_path.exists()
        with open(self.csv_path, "a", newline="") as f:
            w = csv.DictWriter(f, self.columns)
            if new:
                w.writeheader()
            for i, (x, r) in enumerate(zip(cands, rows, strict=True)):
                row = {
                    "reading": self.reading,
                    "seed": self.seed,
                    "generation": self.generation,
                    "candidate": i,
                    **x,
                    **r,
                }
                w.writerow({k: _fmt(row.get(k, "")) for k in self.columns})

    def _save_state(self) -> None:
        save_state(
            self.state_path,
            {"cma": self.cma, "generation": self.generation, "reading": self.reading,
             "seed": self.seed},
        )  # fmt: skip


def save_state(path: Path, state: dict) -> None:
    """A search's state pickled to ``path`` through a temporary file: a kill while
    writing leaves the previous state whole (what ``--resume`` reads)."""
    tmp = path.with_suffix(".tmp")
    with open(tmp, "wb") as f:
        pickle.dump(state, f)
    tmp.replace(path)


def write_probes(probes: list[dict], path: Path) -> None:
    """Every probe run of an evaluation: variant, omega (rad/s) and its figures."""
    with open(path, "w", newline="") as f:
        w = csv.DictWriter(f, list(probes[0]))
        w.writeheader()
        for p in probes:
            w.writerow(
                {k: _fmt(float(v) if isinstance(v, np.floating) else v) for k, v in p.items()}
            )


def _fmt(v):
    return f"{v:.6g}" if isinstance(v, float) else v


def read_evaluations(path: Path) -> list[dict]:
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def write_best(
    rows: list[dict], base: RobotParams, fixed: dict, names: list[str], path: Path
) -> dict:
    """The best row's values as robot.yaml keys (the motor mass as a comment's figure);
    ``names``: the values the run searched."""
    best = min(rows, key=lambda r: float(r["total"]))
    x = {k: float(best[k]) for k in names}
    p = body(base, fixed, x)
    keys = [
        "body_mass_kg",
        "beam_linear_density_kg_per_m",
        "foot_linear_density_kg_per_m",
        "joint_damping_n_m_s_per_rad",
        "rotor_offset_y_m",
        "l_o_direction_rad",
    ]
    out = {k: round(float(getattr(p, k)), 4) for k in keys}
    doc = {
        **out,
        "search_values": {k: x[k] for k in x},
        "motor_mass_kg (derived)": round(p.motor_mass_kg, 4),
        "score": float(best["total"]),
        "reading": best["reading"],
        "seed": int(best["seed"]),
        "generation": int(best["generation"]),
        "candidate": int(best["candidate"]),
    }
    with open(path, "w") as f:
        yaml.safe_dump(doc, f, sort_keys=False)
    return doc


def plot_search(rows: list[dict], names: list[str], path: Path) -> None:
    """Score per evaluation (and best so far), and each searched value per evaluation."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    total = np.array([float(r["total"]) for r in rows])
    fig, axes = plt.subplots(len(names) + 1, 1, figsize=(7, 1.6 * (len(names) + 1)), sharex=True)
    axes[0].plot(total, ".", ms=3, label="candidate")
    axes[0].plot(np.minimum.accumulate(total), "-", label="best so far")
    axes[0].set_ylabel("penalty")
    axes[0].set_yscale("symlog", linthresh=0.1)
    axes[0].legend(fontsize=7)
    best = int(np.argmin(total))
    for ax, k in zip(axes[1:], names, strict=True):
        v = np.array([float(r[k]) for r in rows])
        ax.plot(v, ".", ms=3)
        ax.axhline(v[best], color="C1", lw=0.8)
        ax.set_ylabel(k.replace("_", " "), fontsize=6)
    axes[-1].set_xlabel("evaluation")
    fig.suptitle(f"CMA-ES calibration ({rows[0]['reading']}, seed {rows[0]['seed']})", fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def plot_tradeoff(rows: list[dict], cfg: dict, path: Path) -> None:
    """The steering trade-off of every candidate: the slow gait's long-run heading rate
    (deg/s) against the fast gait's turn radius (m, its speed over its heading rate),
    coloured by the slow gait's speed; the targets as lines, the best candidate ringed."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    def col(name):
        return np.array([float(r[name]) if r.get(name) not in (None, "") else np.nan for r in rows])

    slow_turn, slow_v = col("slow_turn_deg_s"), col("slow_speed_mm_s")
    radius = 1e-3 * col("fast_speed_mm_s") / np.radians(np.maximum(col("fast_turn_deg_s"), 1e-6))
    tg = cfg["targets"]
    fig, ax = plt.subplots(figsize=(6.4, 4.4))
    sc = ax.scatter(slow_turn, radius, c=np.log10(np.maximum(slow_v, 1e-3)), s=12, cmap="viridis")
    fig.colorbar(sc, ax=ax, label="log10 slow speed (mm/s)")
    best = int(np.nanargmin(col("total")))
    ax.scatter(slow_turn[best], radius[best], s=90, facecolors="none", edgecolors="C3")
    ax.axvline(math.degrees(tg["slow_min_turn_rad_s"]), color="C3", lw=0.8, ls="--")
    if "fast_min_turn_radius_m" in tg:  # the earlier configuration judged a turn rate
        ax.axhline(tg["fast_min_turn_radius_m"], color="C3", lw=0.8, ls="--")
    ax.set_yscale("log")
    ax.set_xlabel("slow attractor: long-run heading rate (deg/s, nominal body)")
    ax.set_ylabel("fast attractor: turn radius (m)")
    ax.set_title("wanted: right of and above the dashed lines", fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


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


@interruptible("hopper-calibrate")
def main(argv=None) -> int:
    ap = OneLineParser(
        prog="hopper-calibrate",
        description="Calibrate the body against the paper's behaviour statements (CMA-ES).",
    )
    ap.add_argument("--config", type=Path, default=None, help="calibration YAML")
    ap.add_argument("--model", default=None, help="base robot YAML (default config/robot.yaml)")
    ap.add_argument("--reading", default="body_without_rotor", help="a reading of the config")
    ap.add_argument(
        "--generations",
        type=int_in(0),
        default=15,
        help="CMA-ES generations (0: score --start only)",
    )
    ap.add_argument("--start", type=Path, help="YAML of searched values to start from (best.yaml)")
    ap.add_argument("--seed", type=int, default=1, help="optimiser seed (default 1)")
    ap.add_argument("--jobs", type=int_in(1), default=2, help="worker processes (default 2)")
    ap.add_argument("--resume", action="store_true", help="go on from OUT/cma_state.pkl")
    ap.add_argument("--out", type=Path, required=True, help="output directory")
    args = ap.parse_args(argv)
    try:
        cfg = load_config(args.config)
        base = load_robot_params(args.model)
        if args.reading not in cfg["readings"]:
            raise ParameterError(f"--reading must be one of {', '.join(cfg['readings'])}")
        start = load_start(args.start) if args.start else None
        cal = Calibration(cfg, base, args.reading, args.out, args.seed, start)
        if args.resume:
            cal.resume()
        elif cal.csv_path.exists():
            raise ParameterError(f"{cal.csv_path} exists: pass --resume or another --out")
    except (ParameterError, OSError, KeyError, yaml.YAMLError) as e:
        print(f"hopper-calibrate: {e}", file=sys.stderr)
        return ExitCode.USAGE
    args.out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    bodies = cal.run(args.generations, args.jobs)
    minutes = (time.perf_counter() - t0) / 60
    runs = bodies * len(run_list(cfg))
    print(
        f"throughput: {bodies} bodies ({runs} runs) in {minutes:.1f} min on {args.jobs} "
        f"workers: {bodies / minutes:.1f} body evaluations per minute"
    )
    rows = read_evaluations(cal.csv_path)
    best = write_best(rows, base, cal.fixed, cal.space.names, args.out / "best.yaml")
    plot_search(rows, cal.space.names, args.out / "search.png")
    plot_tradeoff(rows, cfg, args.out / "tradeoff.png")
    values = ", ".join(f"{k}={v}" for k, v in best.items() if k.endswith(("_per_m", "_rad", "_m")))
    print(f"best penalty {best['score']:.3f}: motor {best['motor_mass_kg (derived)']} kg, {values}")
    print(f"wrote {cal.csv_path}, best.yaml, search.png and tradeoff.png in {args.out}")
    return ExitCode.OK


if __name__ == "__main__":
    raise SystemExit(main())
