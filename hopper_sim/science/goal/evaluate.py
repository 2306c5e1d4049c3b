"""A candidate's evaluation: the worker tasks (Sec. 3.2's statements, the screen's
proxies, the 250 s trials), the evaluation of a generation with its gate, the goal score
of a sweep and the objective the search minimises; the verbs built on them (score one
candidate, screen listed bodies, score a noise sweep's summary)."""

from __future__ import annotations

import csv
import math
import time
from pathlib import Path

import numpy as np

from hopper_sim.analysis.goal_score import goal_score
from hopper_sim.body.robot_params import RobotParams
from hopper_sim.common.seeds import trial_seed
from hopper_sim.science.calibration.statements import load_config as calibration_config
from hopper_sim.science.calibration.statements import nominal_statements
from hopper_sim.science.goal.candidates import (
    SCREENED,
    bodies_of,
    find_candidate,
    noise_of,
    scale_label,
    seeds,
)
from hopper_sim.science.goal.store import TrialStore, executor, run_tasks
from hopper_sim.science.goal.tables import append_rows, columns, write_sweep
from hopper_sim.science.goal.trial import PROXY_KEYS, asm_trial, facing_goal, proxies

NOT_SWEPT = 10.0  # objective floor of a candidate the statements' gate stops
INVALID = 100.0  # a body the model refuses
KEY_FIELDS = ("cid", "kind", "sigma", "seed")  # a stored task's key, not its figures


# ------------------------------------------------------------------- worker tasks
def statements_task(params: RobotParams, cfg: dict) -> dict:
    """Sec. 3.2's statements on the nominal body (``nominal_statements``: the calibration's
    penalties and targets, the turning ones off), the config's ``statements`` runs."""
    st = cfg["statements"]
    tg = calibration_config()["targets"]
    return nominal_statements(params, st["still_rad_s"], st["duration_s"], tg)


def proxies_task(params: RobotParams) -> dict:
    """The screen's proxies of one body (``trial.proxies``, one fixed noise seed)."""
    return proxies(params, seed=trial_seed(50.0, 2000))


def trial_task(
    params: RobotParams, sigma: float, seed: int, goal: tuple, duration_s: float, asm=None
):  # fmt: skip
    """One trial's summary row: noise ``sigma``, noise ``seed``, goal ``goal`` (m, the body's
    start frame), ``duration_s`` s; ``asm``: asm_node.yaml overrides (``noise_of``)."""
    return asm_trial(params, sigma, seed, duration_s, goal_m=goal, asm_overrides=asm).row


# ------------------------------------------------------------------- evaluation
def probe_tasks(bodies: dict, cfg: dict) -> dict[tuple, tuple]:
    """Each body's statements runs and proxies: the seconds-long tasks before a sweep."""
    tasks = {(c, "statements", None, None): (statements_task, (p, cfg)) for c, p in bodies.items()}
    tasks.update({(c, "proxies", None, None): (proxies_task, (p,)) for c, p in bodies.items()})
    return tasks


def control_asm(asm: dict | None, goal: tuple) -> dict:
    """The control of a sweep's trial with its goal at ``goal`` (m, from the start):
    ``asm_params.control_overrides``."""
    from hopper_asm.asm_params import control_overrides

    return control_overrides(asm, math.hypot(*goal))


def sweep_tasks(row: dict, body: RobotParams, cfg: dict, trials) -> dict[tuple, tuple]:
    """The 250 s trials of one candidate's sweep, one per (sigma, seed) of ``trials``,
    from its facing reading and noise reading (``row``); where the config's
    ``score: control`` is set, each with its control beside it (kind ``control``)."""
    goal, asm = facing_goal(row["facing_rad"]), noise_of(row)
    dur = cfg["duration_s"]
    out = {(row["cid"], "trial", s, seed): (trial_task, (body, s, seed, goal, dur, asm))
           for s, seed in trials}  # fmt: skip
    if cfg["score"].get("control"):
        ctl = control_asm(asm, goal)
        out.update({(row["cid"], "control", s, seed): (trial_task, (body, s, seed, goal, dur, ctl))
                    for s, seed in trials})  # fmt: skip
    return out


def advantages(cid: str, cfg: dict, store: TrialStore, held_out=False) -> dict:
    """Per sigma, the feedback's advantage over its control (m, control minus feedback in
    average distance, mean and standard error over the seeds); {} without controls."""
    out = {}
    for s in cfg["sigmas"]:
        keys = [(sg, seed) for sg, _t, seed in seeds(cfg, held_out) if sg == float(s)]
        pairs = [(store.rows.get((cid, "trial", *k)), store.rows.get((cid, "control", *k)))
                 for k in keys]  # fmt: skip
        d = [c["mean_distance_m"] - f["mean_distance_m"] for f, c in pairs
             if f and c and "error" not in f and "error" not in c]  # fmt: skip
        if d:
            se = float(np.std(d, ddof=1) / math.sqrt(len(d))) if len(d) > 1 else math.nan
            out.update({f"advantage_{float(s):g}_m": float(np.mean(d)),
                        f"advantage_{float(s):g}_se_m": se})  # fmt: skip
    return out


def _gated(row: dict, st: dict, px: dict, cfg: dict, gate: bool) -> bool:
    """Whether a candidate's probes stop it before its sweep (a failed probe, or its
    statements above the config's gate where ``gate``), noting why in ``row``."""
    if "error" in st or "error" in px or (gate and st["statements"] > cfg["statements"]["gate"]):
        objective = NOT_SWEPT + st.get("statements", INVALID)
        row.update(objective=objective, note="not swept: statements")
        return True
    return False


def evaluate(
    pool, base, cfg: dict, cands: list[dict], store: TrialStore, held_out=False, progress=None,
    gate=True,
):  # fmt: skip
    """One row per candidate (searched values): its statements, proxies and (under the
    gate, or always where ``gate`` is False) its sweep's score on the tuning (or
    held-out) seeds; the objective the search minimises."""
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
        row.update({k: v for k, v in {**st, **px}.items() if k not in KEY_FIELDS})
        if not _gated(row, st, px, cfg, gate):
            sweep.update(sweep_tasks(row, bodies[c], cfg, trials))
    run_tasks(pool, sweep, store, progress)
    for row in rows:
        if "objective" not in row:
            row.update(sweep_score(row, cfg, store, held_out))
    return rows


def sweep_trials(cid: str, cfg: dict, store: TrialStore, held_out=False) -> list[dict]:
    """The stored trials of candidate ``cid``'s sweep on the tuning (or held-out) seeds."""
    return [store.rows[(cid, "trial", s, seed)] for s, _t, seed in seeds(cfg, held_out)]


def sweep_score(row: dict, cfg: dict, store: TrialStore, held_out=False) -> dict:
    """The goal score of a candidate's stored trials and the objective."""
    trials = sweep_trials(row["cid"], cfg, store, held_out)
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
    out.update(advantages(row["cid"], cfg, store, held_out))
    for s, v in sc.stats.items():
        out.update(
            {f"avg_{s:g}_m": v.avg_m, f"min_{s:g}_m": v.min_m, f"switches_{s:g}": v.switches_median}
        )
    return out


# ------------------------------------------------------------------- verbs
def score_candidate(out: Path, cfg: dict, base: RobotParams, which: str, checks: dict,
                    held_out: bool, jobs: int, scheduler=None, log=print) -> None:  # fmt: skip
    """Candidate ``which`` of ``out`` (``find_candidate``) swept on the tuning or the
    held-out seeds without the gate, on ``jobs`` workers (or the Dask ``scheduler``):
    its score printed, its sweep written (``write_sweep``) and its row appended to
    OUT/scores_<seeds>.csv. ``checks``: the perturbations and readings of a check
    (``candidates.SCALES``, ``WHITE``, ``NOISE_GAIN``) added to its values."""
    x = {**find_candidate(out, cfg, which), **checks}
    out.mkdir(parents=True, exist_ok=True)
    store = TrialStore(out / "trials.jsonl")
    before = len(store.rows)
    t0 = time.perf_counter()
    with executor(jobs, scheduler) as pool:
        row = evaluate(pool, base, cfg, [x], store, held_out=held_out, gate=False)[0]
    wall = time.perf_counter() - t0
    which = "held-out" if held_out else "tuning"
    log(f"throughput: {len(store.rows) - before} runs in {wall:.1f} s on {jobs} workers")
    log(f"candidate {row['cid']} on the {which} seeds: "
        f"objective {row['objective']:.4f} {row.get('note', '')}")  # fmt: skip
    if "goal_total" in row:
        trials = sweep_trials(row["cid"], cfg, store, held_out)
        sc = goal_score(trials, cfg["score"]["margin_m"], cfg["score"]["switches_200"])
        log("\n".join(sc.lines()))
        adv = advantages(row["cid"], cfg, store, held_out)
        for s in cfg["sigmas"]:
            if f"advantage_{float(s):g}_m" in adv:
                v, se = adv[f"advantage_{float(s):g}_m"], adv[f"advantage_{float(s):g}_se_m"]
                log(
                    f"sigma {float(s):g}: the feedback's advantage over its control "
                    f"{v:+.3f} +- {se:.3f} m (control minus feedback, in average distance)"
                )
        write_sweep(out / row["cid"], f"{which}{scale_label(x)}", trials)
    names = list(cfg["search"])
    append_rows(out / f"scores_{which}.csv", columns(names, cfg["sigmas"]), [row], -1, names)


def screen(out: Path, cfg: dict, base: RobotParams, source: Path, limit: int | None,
           jobs: int, scheduler=None, log=print) -> None:  # fmt: skip
    """The proxies of the bodies listed in CSV ``source`` (its first ``limit`` rows; a
    searched value it lacks: the config's start; the start's reading of the facing) into
    OUT/screen.csv, on ``jobs`` workers (or the Dask ``scheduler``)."""
    names = [n for n in cfg["search"] if n != "facing"]
    src = list(csv.DictReader(open(source)))[:limit]
    out.mkdir(parents=True, exist_ok=True)
    cands = [{**{n: float(r[n]) if r.get(n) not in (None, "") else float(cfg["start"][n])
                 for n in names}, **SCREENED} for r in src]  # fmt: skip
    store = TrialStore(out / "trials.jsonl")
    rows, bodies = bodies_of(base, cands)  # a body the model refuses is left out
    with executor(jobs, scheduler) as pool:
        tasks = {(c, "proxies", None, None): (proxies_task, (p,)) for c, p in bodies.items()}
        run_tasks(pool, tasks, store)
    cols = ["generation", "index", "cid", *names, *PROXY_KEYS, "error"]
    rows = [{**r, **store.rows[(r["cid"], "proxies", None, None)]} for r in rows
            if r["cid"] in bodies]  # fmt: skip
    append_rows(out / "screen.csv", cols, rows, -1, names)
    log(f"screened {len(rows)} bodies into {out / 'screen.csv'}")


def shape(summary: Path, cfg: dict) -> list[str]:
    """The goal score of a noise sweep's ``summary.csv`` as lines of text."""
    rows = list(csv.DictReader(open(summary)))
    return goal_score(rows, cfg["score"]["margin_m"], cfg["score"]["switches_200"]).lines()
