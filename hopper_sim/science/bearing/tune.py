"""The bearing activity's open values (``bearing_a_min``, k) tuned on seeds of their own
(``config/bearing_tune.yaml``), before a check on the held-out ones.

Each setting's trials run on the physics and ASM cores in one loop
(``goal.trial.asm_trial``, the graph's trials bit for bit), every one kept as it ends
(``DIR/tune_trials.jsonl``: a stopped tuning resumes re-running nothing). The table is
one row per setting and sigma (``noise.curve.table``'s columns); the choice is the config's
rule: the lowest average distance, a tie going to the lower minimum.
"""

from __future__ import annotations

import hashlib
from pathlib import Path

import yaml

from hopper_sim.body.robot_params import load_robot_params
from hopper_sim.common import contract
from hopper_sim.common.paper import TRIAL_DURATION_S
from hopper_sim.common.param_spec import ParameterError
from hopper_sim.common.seeds import trial_seed
from hopper_sim.science.goal.evaluate import trial_task
from hopper_sim.science.goal.store import TrialStore, executor, run_tasks
from hopper_sim.science.goal.trial import PAPER_GOAL_M
from hopper_sim.science.noise.curve import table as curve_table

CONFIG = contract.REPO_ROOT / "hopper_sim" / "config" / "bearing_tune.yaml"
TIE_M = 1e-3  # averages this close count as a tie (the minimum decides)


def load_config(path: Path | None = None) -> dict:
    """The tuning's config, its settings checked against asm_node.yaml's specs
    (ParameterError) and its trials kept apart from the held-out ones (the goal search's
    ``held_out_trials``, the campaign's)."""
    from hopper_asm.asm_params import asm_params
    from hopper_sim.science.goal.candidates import load_config as goal_config

    cfg = yaml.safe_load(Path(path or CONFIG).read_text())
    cfg.setdefault("duration_s", TRIAL_DURATION_S)  # the paper's, unless it names one
    for s in cfg["settings"]:
        asm_params(**setting_overrides(s))
    held_out = goal_config()["seeds"]["held_out_trials"]
    shared = set(cfg["tuning_trials"]) & set(held_out)
    if shared:
        raise ParameterError(
            f"tuning trials {sorted(shared)} are held-out trials ({min(held_out)}-{max(held_out)})"
        )
    return cfg


def setting_overrides(setting: dict) -> dict:
    """The ASM overrides of a setting: the bearing activity with the setting's values."""
    return {"activity": "bearing", **setting}


def setting_label(setting: dict) -> str:
    """8 hex digits naming a setting's overrides (its trials' key in the store)."""
    text = yaml.safe_dump(setting_overrides(setting), sort_keys=True)
    return hashlib.sha1(text.encode()).hexdigest()[:8]


def run(out: Path, cfg: dict, jobs: int, scheduler: str | None = None) -> dict[str, list]:
    """Every tuning trial of every setting not in ``out``'s store yet: label -> rows."""
    out.mkdir(parents=True, exist_ok=True)
    store = TrialStore(out / "tune_trials.jsonl")
    body, duration = load_robot_params(), float(cfg["duration_s"])
    keys = {
        setting_label(s): [
            (setting_label(s), "trial", float(sigma), trial_seed(float(sigma), int(t)))
            for sigma in cfg["sigmas"] for t in cfg["tuning_trials"]
        ]
        for s in cfg["settings"]
    }  # fmt: skip
    overrides = {setting_label(s): setting_overrides(s) for s in cfg["settings"]}
    tasks = {
        k: (trial_task, (body, k[2], k[3], PAPER_GOAL_M, duration, overrides[label]))
        for label, ks in keys.items() for k in ks
    }  # fmt: skip
    with executor(jobs, scheduler) as pool:
        run_tasks(pool, tasks, store)
    return {label: [store.rows[k] for k in ks] for label, ks in keys.items()}


def table(cfg: dict, rows_by_label: dict[str, list]) -> list[dict]:
    """One row per setting and sigma: its values and the noise curve's columns
    (``noise.curve.table``: trials, average and minimum distance with standard errors,
    median switches, unstable share)."""
    from hopper_asm.asm_params import asm_params

    out = []
    for s in cfg["settings"]:
        p = asm_params(**setting_overrides(s))  # the defaults filled in
        values = {"setting": setting_label(s), "bearing_a_min": float(p["bearing_a_min"]),
                  "k": float(p["k"])}  # fmt: skip
        out += [values | r for r in curve_table(rows_by_label[setting_label(s)])]
    return out


def curves(tab: list[dict]) -> dict[str, list[dict]]:
    """``table``'s rows as one curve per setting, labelled by its values."""
    out: dict[str, list[dict]] = {}
    for r in tab:
        out.setdefault(f"a_min {r['bearing_a_min']:g}, k {r['k']:g}", []).append(r)
    return out


def chosen_params(cfg: dict, row: dict) -> dict:
    """A ``hopper-demo --params`` file's contents for the chosen row's setting."""
    setting = next(s for s in cfg["settings"] if setting_label(s) == row["setting"])
    return {"asm": setting_overrides(setting)}


def choose(tab: list[dict]) -> dict:
    """The config's rule: the lowest average distance; averages within ``TIE_M`` of it
    go to the lowest minimum distance."""
    best = min(r["avg_m"] for r in tab)
    return min((r for r in tab if r["avg_m"] - best <= TIE_M), key=lambda r: r["min_m"])
