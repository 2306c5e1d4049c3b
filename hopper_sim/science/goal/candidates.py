"""The goal search's candidates: its config (``config/goal_search.yaml``), the body and
the readings of a candidate's searched values, its stable id, its noise seeds, where a
candidate of a search directory is found again, and a candidate exported as the graph
runs it."""

from __future__ import annotations

import csv
import hashlib
import json
import math
from pathlib import Path

import yaml

from hopper_asm.asm import NoiseModel
from hopper_sim.body.robot_params import RobotParams
from hopper_sim.common.cells import cell
from hopper_sim.common.paper import PAPER_SIGMAS as SIGMAS
from hopper_sim.common.paper import TRIAL_DURATION_S
from hopper_sim.common.param_spec import ParameterError
from hopper_sim.common.seeds import trial_seed
from hopper_sim.science.calibration.body import body, variant
from hopper_sim.science.goal.trial import facing_goal

CONFIG = Path(__file__).resolve().parents[2] / "config" / "goal_search.yaml"
SCALES = ("motor_scale", "damping_scale")  # a check's perturbations (calibration.body.variant)
# A check's other reading of Eq. 12's noise (asm.py, NoiseModel): 1 = ``white``; absent,
# asm_node.yaml's (``held``). Part of the candidate's id, not of its body.
WHITE = "white_noise"
# The scale of Eq. 12's noise (asm_node.yaml ``noise_gain``, its band identified on Fig. 8:
# config/noise_scale.yaml); absent, asm_node.yaml's. Part of the id, not of the body.
NOISE_GAIN = "noise_gain"
NOT_BODY = ("facing", WHITE, NOISE_GAIN, *SCALES)
CANDIDATE_FILES = ("evaluations.csv", "screen.csv", "map.csv")  # where OUT lists bodies
SCREENED = {"facing": 0.0}  # the calibration's reading of the start for a screened body


def load_config(path: Path | None = None) -> dict:
    """The goal search's YAML (default ``config/goal_search.yaml``); its ``sigmas`` the
    paper's (``common.paper``) where it names none, and its trial's ``duration_s``."""
    with open(path or CONFIG) as f:
        cfg = yaml.safe_load(f)
    cfg.setdefault("sigmas", list(SIGMAS))
    cfg.setdefault("duration_s", TRIAL_DURATION_S)
    return cfg


def facing_rad(x: dict) -> float:
    """The discrete reading of "facing +x" (config: ``facing`` below 0.5: 0, else pi)."""
    return 0.0 if x["facing"] < 0.5 else math.pi


def candidate_body(base: RobotParams, x: dict) -> RobotParams:
    """The robot of searched values ``x`` (``facing`` is a reading of the start, not of
    the body); the motor mass becomes the foot's density, M kept (``calibration.body``);
    ``motor_scale`` / ``damping_scale``, where given, perturb the result (M kept)."""
    p = body(base, {}, {k: v for k, v in x.items() if k not in NOT_BODY})
    scales = {k: x[k] for k in SCALES if k in x}
    return variant(p, scales)[0] if scales else p


def candidate_id(x: dict) -> str:
    """A stable name of searched values (12 hex digits of their rounded JSON)."""
    text = json.dumps({k: round(float(v), 9) for k, v in sorted(x.items())})
    return hashlib.sha1(text.encode()).hexdigest()[:12]


def scale_label(x: dict) -> str:
    """``_motor1.1_damping0.9_gain1.3``-style suffix of a check ('' for the body)."""
    gain = f"_gain{x[NOISE_GAIN]:g}" if NOISE_GAIN in x else ""
    scales = "".join(f"_{k.split('_')[0]}{x[k]:g}" for k in SCALES if k in x)
    return scales + gain + ("_white" if x.get(WHITE) else "")


def noise_of(x: dict) -> dict | None:
    """The ASM overrides of a candidate's noise readings (``WHITE``, ``NOISE_GAIN``), or
    None where it has none."""
    out = {"noise_model": NoiseModel.WHITE.value} if x.get(WHITE) else {}
    if NOISE_GAIN in x:
        out[NOISE_GAIN] = float(x[NOISE_GAIN])
    return out or None


def seeds(cfg: dict, held_out: bool) -> list[tuple[float, int, int]]:
    """(sigma, trial, seed) of the tuning or the held-out trials."""
    trials = cfg["seeds"]["held_out_trials" if held_out else "tuning_trials"]
    return [(float(s), int(t), trial_seed(float(s), int(t))) for s in cfg["sigmas"] for t in trials]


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


def export(out: Path, cfg: dict, base: RobotParams, which: str, checks=None, log=print) -> None:
    """Candidate ``which`` of search directory ``out`` as the graph runs it:
    OUT/<cid>/robot.yaml (the whole model) and OUT/<cid>/params.yaml (the sim's model
    file and goal, the ASM's noise readings: ``hopper-demo --params``). ``checks``: the
    readings added to its values (``NOISE_GAIN``, ``WHITE``, ``SCALES``)."""
    x = {**find_candidate(out, cfg, which), **(checks or {})}
    cid, p = candidate_id(x), candidate_body(base, x)
    d = out / cid
    d.mkdir(parents=True, exist_ok=True)
    model = (d / "robot.yaml").resolve()
    model.write_text(
        f"# Candidate {cid} of {out} (hopper-goal-search export): searched values\n"
        + "".join(f"#   {k}: {cell(v)}\n" for k, v in x.items())
        + yaml.safe_dump(p.to_dict(), sort_keys=False)
    )
    gx, gy = facing_goal(facing_rad(x))
    params = {"sim": {"model_file": str(model), "goal_x_m": float(gx), "goal_y_m": float(gy)}}
    params.update({"asm": noise_of(x)} if noise_of(x) else {})
    (d / "params.yaml").write_text(yaml.safe_dump(params, sort_keys=False))
    log(f"wrote {model} and {d / 'params.yaml'}")
