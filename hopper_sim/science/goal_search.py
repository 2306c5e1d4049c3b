"""Identify the body on the paper's outcome: CMA-ES over the values the paper leaves open,
Fig. 9's shape on tuning seeds as the objective, Sec. 3.2's statements as constraints
(``config/goal_search.yaml``: ranges, seeds, gate, weights). Physics core and ASM core in
one loop (``goal_approach.asm_trial``: the graph's trajectories bit for bit).

``hopper-goal-search search --out DIR [--generations N] [--jobs J] [--resume]``
    Each candidate: the statements' three probe runs and the screen's proxies (seconds),
    then, under the gate, the reduced sweep (4 sigmas x the tuning seeds x 250 s) scored
    by ``analysis.goal_score``. Every trial lands in ``DIR/trials.jsonl`` as it ends, every
    candidate in ``DIR/evaluations.csv``; ``--resume`` goes on from ``DIR/state.pkl``
    re-running nothing already in trials.jsonl (a generation is asked before it runs and
    kept, so a stop mid-generation loses at most the running trials).
``hopper-goal-search screen --out DIR --from CSV [--limit N] [--jobs J]``
    The proxies of bodies already evaluated elsewhere (a calibration's evaluations.csv).
``hopper-goal-search score --out DIR --candidate ID [--held-out] [--jobs J]``
    One candidate of DIR (or the start) swept on the tuning or the held-out seeds.
``hopper-goal-search export --out DIR --candidate ID``
    The candidate's model file and the ``hopper-demo --params`` file that runs it.
``hopper-goal-search map --out DIR [--points N] [--steps K]``
    Where in the box sigma 150 beats sigma 50 (``goal_map``): a Sobol sample of the
    volume and a slice over its two most influential unknowns.
"""

from __future__ import annotations

import contextlib
import csv
import hashlib
import json
import math
import pickle
import sys
import time
from concurrent.futures import FIRST_COMPLETED, wait
from pathlib import Path

import numpy as np
import yaml
from cmaes import CMA

from hopper_asm.asm import NoiseModel
from hopper_sim.analysis.goal_score import goal_score
from hopper_sim.body.robot_params import RobotParams, load_robot_params
from hopper_sim.common.cli import OneLineParser, float_in
from hopper_sim.common.param_spec import ParameterError
from hopper_sim.launch.campaign import trial_seed
from hopper_sim.launch.workers import interruptible, worker_pool
from hopper_sim.science import calibrate
from hopper_sim.science.goal_approach import asm_trial, facing_goal, proxies

CONFIG = Path(__file__).resolve().parents[1] / "config" / "goal_search.yaml"
NOT_SWEPT = 10.0  # objective floor of a candidate the statements' gate stops
INVALID = 100.0  # a body the model refuses


def load_config(path: Path | None = None) -> dict:
    with open(path or CONFIG) as f:
        return yaml.safe_load(f)


def facing_rad(x: dict) -> float:
    """The discrete reading of "facing +x" (config: ``facing`` below 0.5: 0, else pi)."""
    return 0.0 if x["facing"] < 0.5 else math.pi


SCALES = ("motor_scale", "damping_scale")  # a check's perturbations (calibrate.variant)
# A check's other reading of Eq. 12's noise (asm.py, NoiseModel): 1 = ``white``; absent,
# asm_node.yaml's (``held``). Part of the candidate's id, not of its body.
WHITE = "white_noise"
# The scale of Eq. 12's noise (asm_node.yaml ``noise_gain``, identified on Fig. 8:
# config/noise_scale.yaml); absent, asm_node.yaml's. Part of the id, not of the body.
NOISE_GAIN = "noise_gain"
NOT_BODY = ("facing", WHITE, NOISE_GAIN, *SCALES)


def candidate_body(base: RobotParams, x: dict) -> RobotParams:
    """The robot of searched values ``x`` (``facing`` is a reading of the start, not of
    the body); the motor mass becomes the foot's density, M kept (``calibrate.body``);
    ``motor_scale`` / ``damping_scale``, where given, perturb the result (M kept)."""
    p = calibrate.body(base, {}, {k: v for k, v in x.items() if k not in NOT_BODY})
    scales = {k: x[k] for k in SCALES if k in x}
    return calibrate.variant(p, scales)[0] if scales else p


def candidate_id(x: dict) -> str:
    """A stable name of searched values (12 hex digits of their rounded JSON)."""
    text = json.dumps({k: round(float(v), 9) for k, v in sorted(x.items())})
    return hashlib.sha1(text.encode()).hexdigest()[:12]


def seeds(cfg: dict, held_out: bool) -> list[tuple[float, int, int]]:
    """(sigma, trial, seed) of the tuning or the held-out trials."""
    trials = cfg["seeds"]["held_out_trials" if held_out else "tuning_trials"]
    return [(float(s), int(t), trial_seed(float(s), int(t))) for s in cfg["sigmas"] for t in trials]


# ------------------------------------------------------------------- worker tasks
def statements_task(params: RobotParams, cfg: dict) -> dict:
    """Sec. 3.2's statements on the nominal body: still / slow / fast penalties of three
    constant-omega runs (``calibrate``'s penalties and targets, the turning ones off)."""
    st = cfg["statements"]
    tg = {
        **calibrate.load_config()["targets"],
        "slow_min_turn_rad_s": 1e-12,
        "fast_min_turn_radius_m": 0.0,
    }
    runs = {
        w: calibrate.probe(params, st[k], st["duration_s"], 0.0)
        for k, w in (("still_rad_s", "still"), ("slow_rad_s", "slow"), ("fast_rad_s", "fast"))
    }
    slow = runs["slow"]
    out = {
        "statements": calibrate.still_penalty(runs["still"], tg)
        + calibrate.slow_penalty(slow, tg)
        + calibrate.fast_penalty(runs["fast"], slow.speed_m_s, tg),
        "slow_D_m_mm_s": 1e3 * slow.speed_m_s,
        "slow_sigma_theta_rad": slow.sigma_theta_rad,
        "fast_D_m_mm_s": 1e3 * runs["fast"].speed_m_s,
        "fast_sigma_theta_rad": runs["fast"].sigma_theta_rad,
    }
    return out


def proxies_task(params: RobotParams) -> dict:
    return proxies(params, seed=trial_seed(50.0, 2000))


def trial_task(
    params: RobotParams, sigma: float, seed: int, goal: tuple, duration_s: float, asm=None
):  # fmt: skip
    """One trial's summary row; ``asm``: asm_node.yaml overrides (``noise_of``)."""
    return asm_trial(params, sigma, seed, duration_s, goal_m=goal, asm_overrides=asm).row


def noise_of(x: dict) -> dict | None:
    """The ASM overrides of a candidate's noise reading (``WHITE``, ``NOISE_GAIN``), or
    None where it has none."""
    out = {"noise_model": NoiseModel.WHITE.value} if x.get(WHITE) else {}
    if NOISE_GAIN in x:
        out[NOISE_GAIN] = float(x[NOISE_GAIN])
    return out or None


def _safe(fn, *args):
    try:
        return fn(*args)
    except RuntimeError as e:  # the body cannot stand (settle) or the ASM failed
        return {"error": str(e)}


@contextlib.contextmanager
def executor(jobs: int = 2, scheduler: str | None = None):
    """Where the tasks run: ``jobs`` local worker processes, or the Dask cluster at the
    ``scheduler`` address (its executor gives the same futures; nothing is shared but the
    tasks' arguments and results)."""
    if scheduler:
        from distributed import Client

        with Client(scheduler) as client, client.get_executor(pure=False) as pool:
            yield pool
    else:
        with worker_pool(jobs) as pool:
            yield pool


# ------------------------------------------------------------------- the store
class TrialStore:
    """Every finished task of a search, one JSON line each (``trials.jsonl``), keyed
    (candidate id, kind, sigma, seed): what ``--resume`` never runs again."""

    def __init__(self, path: Path):
        self.path, self.rows = path, {}
        if path.exists():
            text = path.read_text()
            if text and not text.endswith("\n"):  # cut by a kill: the next line starts afresh
                with open(path, "a") as f:
                    f.write("\n")
            for line in text.splitlines():
                try:
                    r = json.loads(line)
                except json.JSONDecodeError:  # a line cut by a kill: run it again
                    continue
                self.rows[self.key(r)] = r

    @staticmethod
    def key(r: dict) -> tuple:
        return (r["cid"], r["kind"], r.get("sigma"), r.get("seed"))

    def put(self, r: dict) -> None:
        self.rows[self.key(r)] = r
        with open(self.path, "a") as f:
            f.write(json.dumps(r) + "\n")


def run_tasks(pool, tasks: dict[tuple, tuple], store: TrialStore, progress=None) -> None:
    """Run every task ``key -> (fn, args)`` not in ``store`` yet on ``pool``, storing each
    result (with its key's fields) as it ends."""
    futs = {}
    for key, (fn, args) in tasks.items():
        if key not in store.rows:
            futs[pool.submit(_safe, fn, *args)] = key
    while futs:
        done, _ = wait(futs, return_when=FIRST_COMPLETED)
        for fut in done:
            cid, kind, sigma, seed = futs.pop(fut)
            store.put({"cid": cid, "kind": kind, "sigma": sigma, "seed": seed, **fut.result()})
            if progress:
                progress(kind)


# ------------------------------------------------------------------- evaluation
def bodies_of(base: RobotParams, cands: list[dict]) -> tuple[list[dict], dict]:
    """One row per candidate (its id, values and facing reading, a ``note`` where the
    model refuses the body) and the bodies the model takes, by id."""
    rows, bodies = [], {}
    for x in cands:
        cid = candidate_id(x)
        row = {"cid": cid, **x, "facing_rad": facing_rad(x)}
        try:
            bodies[cid] = candidate_body(base, x)
        except ParameterError as e:
            row["note"] = f"invalid body: {e}"
        rows.append(row)
    return rows, bodies


def probe_tasks(bodies: dict, cfg: dict) -> dict[tuple, tuple]:
    """Each body's statements runs and proxies: the seconds-long tasks before a sweep."""
    tasks = {(c, "statements", None, None): (statements_task, (p, cfg)) for c, p in bodies.items()}
    tasks.update({(c, "proxies", None, None): (proxies_task, (p,)) for c, p in bodies.items()})
    return tasks


def sweep_tasks(row: dict, body: RobotParams, cfg: dict, trials) -> dict[tuple, tuple]:
    """The 250 s trials of one candidate's sweep, one per (sigma, seed) of ``trials``,
    from its facing reading and noise reading (``row``)."""
    goal, asm = facing_goal(row["facing_rad"]), noise_of(row)
    return {
        (row["cid"], "trial", s, seed): (trial_task, (body, s, seed, goal, cfg["duration_s"], asm))
        for s, seed in trials
    }


def evaluate(
    pool, base, cfg: dict, cands: list[dict], store: TrialStore, held_out=False, progress=None,
    gate=True,
):  # fmt: skip
    """One row per candidate: its statements, proxies and (under the gate, or always
    where ``gate`` is False) its sweep's score on the tuning (or held-out) seeds; the
    objective the search minimises."""
    rows, bodies = bodies_of(base, cands)
    for row in rows:
        if row["cid"] not in bodies:
            row["objective"] = INVALID
    run_tasks(pool, probe_tasks(bodies, cfg), store, progress)
    trials = [(sigma, seed) for sigma, _trial, seed in seeds(cfg, held_out)]
    sweep = {}
    for row in rows:
        c = row["cid"]
        if c not in bodies:
            continue
        st, px = store.rows[(c, "statements", None, None)], store.rows[(c, "proxies", None, None)]
        row.update(
            {k: v for k, v in {**st, **px}.items() if k not in ("cid", "kind", "sigma", "seed")}
        )
        if (
            "error" in st
            or "error" in px
            or (gate and st["statements"] > cfg["statements"]["gate"])
        ):
            row.update(
                objective=NOT_SWEPT + st.get("statements", INVALID), note="not swept: statements"
            )
            continue
        sweep.update(sweep_tasks(row, bodies[c], cfg, trials))
    run_tasks(pool, sweep, store, progress)
    for row in rows:
        if "objective" not in row:
            row.update(sweep_score(row, cfg, store, held_out))
    return rows


def sweep_score(row: dict, cfg: dict, store: TrialStore, held_out=False) -> dict:
    """The goal score of a candidate's stored trials and the objective."""
    trials = [store.rows[(row["cid"], "trial", s, seed)] for s, _t, seed in seeds(cfg, held_out)]
    if any("error" in t for t in trials):
        return {
            "objective": INVALID,
            "note": "a trial failed: " + next(t["error"] for t in trials if "error" in t),
        }
    sc = goal_score(trials, cfg["score"]["margin_m"], cfg["score"]["switches_200"])
    out = {
        "objective": sc.total + cfg["statements"]["weight"] * row["statements"],
        "goal_total": sc.total,
        "holds": int(sc.holds),
        "note": "",
    }
    out.update(sc.terms)
    for s, v in sc.stats.items():
        out.update(
            {f"avg_{s:g}_m": v.avg_m, f"min_{s:g}_m": v.min_m, f"switches_{s:g}": v.switches_median}
        )
    return out


TERMS = [
    "avg150_below_50",
    "avg150_below_100",
    "min150_below_50",
    "min150_below_100",
    "avg150_vs_200",
    "min150_vs_200",
    "still_at_50",
    "switching_at_200",
]
FIGURES = [f"{k}_{s}" for s in ("50", "100", "150", "200") for k in ("avg", "min")]
FIGURES = [f"{f}_m" for f in FIGURES] + [f"switches_{s}" for s in ("50", "100", "150", "200")]
PROXIES = [
    "slow_D_m_mm_s",
    "slow_sigma_theta_rad",
    "fast_D_m_mm_s",
    "fast_sigma_theta_rad",
    "fast_rate_deg_s",
    "fast_speed_mm_s",
    "fast_travel_deg",
    "fast_radius_m",
    "slow_turn_deg",
    "slow_heading_sd_deg",
    "slow_speed_mm_s",
    "slow_switches",
]


def columns(names: list[str]) -> list[str]:
    return [
        "generation",
        "index",
        "cid",
        *names,
        "facing_rad",
        "objective",
        "goal_total",
        "holds",
        "statements",
        *TERMS,
        *FIGURES,
        *PROXIES,
        "note",
    ]


def _fmt(v):
    return f"{v:.6g}" if isinstance(v, float) else v


def csv_row(row: dict, exact=()) -> dict:
    """A row's cells: the ``exact`` columns (the searched values) to the last bit, so that
    a candidate read back is the body that ran; other floats to 6 digits."""
    return {k: repr(v) if k in exact and isinstance(v, float) else _fmt(v) for k, v in row.items()}


def append_rows(path: Path, cols: list[str], rows: list[dict], generation: int, exact=()) -> None:
    """Rows appended to a CSV (header first), the ``exact`` columns to the last bit."""
    new = not path.exists()
    with open(path, "a", newline="") as f:
        w = csv.DictWriter(f, cols, extrasaction="ignore")
        if new:
            w.writeheader()
        for i, r in enumerate(rows):
            w.writerow(csv_row({"generation": generation, "index": i, **r}, exact))


class Search:
    """One resumable CMA-ES run over ``config['search']`` (scaled to [0, 1]), in ``out``."""

    def __init__(self, cfg: dict, base: RobotParams, out: Path, seed: int):
        self.cfg, self.base, self.out, self.seed = cfg, base, out, seed
        self.names = list(cfg["search"])
        self.lo = np.array([cfg["search"][k][0] for k in self.names], float)
        self.hi = np.array([cfg["search"][k][1] for k in self.names], float)
        self.state_path, self.csv_path = out / "state.pkl", out / "evaluations.csv"
        self.store = TrialStore(out / "trials.jsonl")
        start = (np.array([cfg["start"][k] for k in self.names]) - self.lo) / (self.hi - self.lo)
        opt = cfg["optimizer"]
        self.cma = CMA(
            mean=np.clip(start, 0, 1),
            sigma=opt["sigma0"],
            seed=seed,
            bounds=np.array([[0.0, 1.0]] * len(self.names)),
            population_size=opt["population"],
        )
        self.generation, self.pending = 0, None

    def values(self, u) -> dict:
        return {
            k: float(v)
            for k, v in zip(self.names, self.lo + np.asarray(u) * (self.hi - self.lo), strict=True)
        }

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
        calibrate.save_state(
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

        while self.generation < generations:
            if self.pending is None:  # asked and kept before it runs: a resume asks nothing new
                self.pending = [self.cma.ask() for _ in range(self.cma.population_size)]
                self._save()
                self.write_asked()
            cands = [self.values(u) for u in self.pending]
            rows = evaluate(pool, self.base, self.cfg, cands, self.store, progress=progress)
            self.cma.tell([(u, r["objective"]) for u, r in zip(self.pending, rows, strict=True)])
            append_rows(self.csv_path, columns(self.names), rows, self.generation, self.names)
            best = min(rows, key=lambda r: r["objective"])
            log(
                f"generation {self.generation}: best objective "
                f"{best['objective']:.3f} ({best['cid']})"
            )
            self.generation, self.pending = self.generation + 1, None
            self._save()


# ------------------------------------------------------------------- command line
CANDIDATE_FILES = ("evaluations.csv", "screen.csv", "map.csv")  # where OUT lists bodies
SCREENED = {"facing": 0.0}  # the calibration's reading of the start for a screened body


def find_candidate(out: Path, cfg: dict, which: str) -> dict:
    """Searched values of ``which``: "start" (the config's), "best" (the lowest objective
    in OUT/evaluations.csv) or a candidate id of OUT's evaluations, screen or map (a
    screened body has no ``facing`` column: the calibration's reading, 0)."""
    names = list(cfg["search"])
    if which == "start":
        return {k: float(cfg["start"][k]) for k in names}
    for name in CANDIDATE_FILES[:1] if which == "best" else CANDIDATE_FILES:
        path = out / name
        rows = list(csv.DictReader(open(path))) if path.exists() else []
        if which == "best":
            rows = sorted(rows, key=lambda r: float(r["objective"]))[:1]
        else:
            rows = [r for r in rows if r["cid"] == which][:1]
        if rows:  # a screened body has no facing column: SCREENED's
            return {k: float(rows[0].get(k) or SCREENED[k] if k in SCREENED else rows[0][k])
                    for k in names}  # fmt: skip
    raise ParameterError(f"no candidate '{which}' in {out} ({', '.join(CANDIDATE_FILES)})")


def cmd_search(args, cfg, base) -> int:
    s = Search(cfg, base, args.out, args.seed)
    if args.resume:
        s.resume()
    elif s.csv_path.exists():
        raise ParameterError(f"{s.csv_path} exists: pass --resume or another --out")
    args.out.mkdir(parents=True, exist_ok=True)
    with executor(args.jobs, args.dask_scheduler) as pool:
        s.run(args.generations, pool)
    return 0


def cmd_score(args, cfg, base) -> int:
    x = find_candidate(args.out, cfg, args.candidate)
    x.update({k: v for k, v in (("motor_scale", args.motor_scale),
                                ("damping_scale", args.damping_scale)) if v != 1.0})  # fmt: skip
    if args.noise_model == NoiseModel.WHITE.value:
        x[WHITE] = 1.0
    if args.noise_gain is not None:
        x[NOISE_GAIN] = args.noise_gain
    args.out.mkdir(parents=True, exist_ok=True)
    store = TrialStore(args.out / "trials.jsonl")
    before = len(store.rows)
    t0 = time.perf_counter()
    with executor(args.jobs, args.dask_scheduler) as pool:
        row = evaluate(pool, base, cfg, [x], store, held_out=args.held_out, gate=False)[0]
    wall = time.perf_counter() - t0
    which = "held-out" if args.held_out else "tuning"
    ran = len(store.rows) - before
    print(f"throughput: {ran} runs in {wall:.1f} s on {args.jobs} workers")
    print(
        f"candidate {row['cid']} on the {which} seeds: "
        f"objective {row['objective']:.4f} {row.get('note', '')}"
    )
    if "goal_total" in row:
        trials = [
            store.rows[(row["cid"], "trial", s, seed)] for s, _t, seed in seeds(cfg, args.held_out)
        ]
        print(
            "\n".join(
                goal_score(trials, cfg["score"]["margin_m"], cfg["score"]["switches_200"]).lines()
            )
        )
        write_sweep(args.out / row["cid"], f"{which}{scale_label(x)}", trials)
    names = list(cfg["search"])
    append_rows(args.out / f"scores_{which}.csv", columns(names), [row], -1, names)
    return 0


def scale_label(x: dict) -> str:
    """``_motor1.1_damping0.9``-style suffix of a perturbed check ('' for the body)."""
    gain = f"_gain{x[NOISE_GAIN]:g}" if NOISE_GAIN in x else ""
    return (
        "".join(f"_{k.split('_')[0]}{x[k]:g}" for k in SCALES if k in x)
        + gain
        + ("_white" if x.get(WHITE) else "")
    )


def write_sweep(d: Path, name: str, trials: list[dict]) -> None:
    """A sweep's trials as ``summary_<name>.csv`` and its Fig. 9 ``fig9_<name>.png`` in d."""
    from hopper_sim.analysis.figures import fig_noise

    d.mkdir(parents=True, exist_ok=True)
    cols = ["sigma", "seed", "unstable", "mean_distance_m", "min_distance_m", "final_distance_m",
            "switches"]  # fmt: skip
    with open(d / f"summary_{name}.csv", "w", newline="") as f:
        w = csv.DictWriter(f, cols, extrasaction="ignore")
        w.writeheader()
        w.writerows({k: _fmt(v) for k, v in t.items()} for t in trials)
    fig_noise(trials, d / f"fig9_{name}.png")


def cmd_screen(args, cfg, base) -> int:
    names = [n for n in cfg["search"] if n != "facing"]
    src = list(csv.DictReader(open(args.source)))[: args.limit]
    args.out.mkdir(parents=True, exist_ok=True)
    cands = [
        {
            **{
                n: float(r[n]) if r.get(n) not in (None, "") else float(cfg["start"][n])
                for n in names
            },
            **SCREENED,
        }
        for r in src
    ]
    store = TrialStore(args.out / "trials.jsonl")
    rows, bodies = bodies_of(base, cands)  # a body the model refuses is left out
    with executor(args.jobs, args.dask_scheduler) as pool:
        tasks = {(c, "proxies", None, None): (proxies_task, (p,)) for c, p in bodies.items()}
        run_tasks(pool, tasks, store)
    cols = ["cid", *names, *PROXIES[4:]]
    rows = [
        {**r, **store.rows[(r["cid"], "proxies", None, None)]} for r in rows if r["cid"] in bodies
    ]
    append_rows(args.out / "screen.csv", ["generation", "index", *cols, "error"], rows, -1, names)
    print(f"screened {len(rows)} bodies into {args.out / 'screen.csv'}")
    return 0


def cmd_export(args, cfg, base) -> int:
    """A candidate as the graph runs it: OUT/<cid>/robot.yaml (the whole model) and
    OUT/<cid>/params.yaml (the sim's model file and goal: ``hopper-demo --params``)."""
    x = find_candidate(args.out, cfg, args.candidate)
    if args.noise_gain is not None:
        x[NOISE_GAIN] = args.noise_gain
    cid, body = candidate_id(x), candidate_body(base, x)
    d = args.out / cid
    d.mkdir(parents=True, exist_ok=True)
    model = (d / "robot.yaml").resolve()
    model.write_text(
        f"# Candidate {cid} of {args.out} (hopper-goal-search export): searched values\n"
        + "".join(f"#   {k}: {v:.6g}\n" for k, v in x.items())
        + yaml.safe_dump(body.to_dict(), sort_keys=False)
    )
    gx, gy = facing_goal(facing_rad(x))
    params = {"sim": {"model_file": str(model), "goal_x_m": float(gx), "goal_y_m": float(gy)}}
    params.update({"asm": noise_of(x)} if noise_of(x) else {})
    (d / "params.yaml").write_text(yaml.safe_dump(params, sort_keys=False))
    print(f"wrote {model} and {d / 'params.yaml'}")
    return 0


def parse_args(argv):
    ap = OneLineParser(prog="hopper-goal-search", description=__doc__.split("\n\n")[0])
    sub = ap.add_subparsers(dest="verb", required=True)
    common = OneLineParser(add_help=False)
    common.add_argument("--out", type=Path, required=True, help="the search's directory")
    common.add_argument(
        "--config", type=Path, default=None, help="search YAML (config/goal_search.yaml)"
    )
    common.add_argument("--model", default=None, help="base robot YAML (config/robot.yaml)")
    common.add_argument("--jobs", type=int, default=2, help="worker processes (default 2)")
    common.add_argument(
        "--dask-scheduler", metavar="ADDRESS", help="run the tasks on a Dask cluster instead"
    )
    s = sub.add_parser("search", parents=[common], help="CMA-ES on the tuning seeds")
    s.add_argument(
        "--generations", type=int, default=10, help="generations in all (resumed ones count)"
    )
    s.add_argument("--seed", type=int, default=1, help="optimiser seed")
    s.add_argument("--resume", action="store_true", help="go on from OUT/state.pkl")
    c = sub.add_parser("score", parents=[common], help="sweep one candidate")
    c.add_argument("--candidate", default="best", help="start | best | a candidate id of OUT")
    c.add_argument("--held-out", action="store_true", help="on the held-out seeds (the check)")
    c.add_argument("--motor-scale", type=float, default=1.0, help="motor mass x this (M kept)")
    c.add_argument("--damping-scale", type=float, default=1.0, help="joint damping x this")
    c.add_argument(
        "--noise-model",
        choices=[m.value for m in NoiseModel],
        default=NoiseModel.HELD.value,
        help="Eq. 12's noise reading (asm_node.yaml noise_model; default held)",
    )
    h = sub.add_parser("shape", help="the goal score of a noise sweep's summary.csv")
    h.add_argument("summary", type=Path, help="summary.csv of hopper-demo --experiment noise-sweep")
    r = sub.add_parser("screen", parents=[common], help="proxies of bodies listed in a CSV")
    r.add_argument(
        "--from", dest="source", type=Path, required=True, help="CSV with the searched names"
    )
    r.add_argument("--limit", type=int, default=None, help="the first N rows only")
    e = sub.add_parser("export", parents=[common], help="a candidate's robot.yaml and --params")
    e.add_argument("--candidate", default="best", help="start | best | a candidate id of OUT")
    for p in (c, e):
        p.add_argument(
            "--noise-gain",
            type=float_in(0.0, 10.0),
            default=None,
            help="Eq. 12's noise scale (asm_node.yaml noise_gain; config/noise_scale.yaml)",
        )
    m = sub.add_parser("map", parents=[common], help="where sigma 150 beats 50 (goal_map)")
    m.add_argument("--points", type=int, default=32, help="Sobol bodies over the box (32)")
    m.add_argument("--steps", type=int, default=5, help="the slice's grid per axis (5)")
    m.add_argument("--seed", type=int, default=1, help="the Sobol scramble's seed (1)")
    m.add_argument("--centre", default="best", help="the slice's other values: start | best | ID")
    args = ap.parse_args(argv)
    scales = [getattr(args, k, 1.0) for k in SCALES]
    if not all(math.isfinite(v) and 0.5 <= v <= 2.0 for v in scales):
        ap.error("--motor-scale and --damping-scale must be in [0.5, 2]")
    if getattr(args, "jobs", 1) < 1 or getattr(args, "generations", 0) < 0:
        ap.error("--jobs must be >= 1 and --generations >= 0")
    if getattr(args, "points", 2) < 2 or getattr(args, "steps", 2) < 2:
        ap.error("--points and --steps must be >= 2")
    return args


def cmd_shape(args) -> int:
    cfg = load_config(None)
    rows = list(csv.DictReader(open(args.summary)))
    sc = goal_score(rows, cfg["score"]["margin_m"], cfg["score"]["switches_200"])
    print("\n".join(sc.lines()))
    return 0


@interruptible("hopper-goal-search")
def main(argv=None) -> int:
    args = parse_args(argv)
    try:
        if args.verb == "shape":
            return cmd_shape(args)
        cfg = load_config(args.config)
        base = load_robot_params(args.model)
        from hopper_sim.science.goal_map import run_map  # it builds on this module

        return {
            "search": cmd_search,
            "score": cmd_score,
            "screen": cmd_screen,
            "export": cmd_export,
            "map": run_map,
        }[args.verb](args, cfg, base)
    except (ParameterError, OSError, KeyError, ValueError, yaml.YAMLError) as e:
        print(f"hopper-goal-search: {e}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    raise SystemExit(main())
