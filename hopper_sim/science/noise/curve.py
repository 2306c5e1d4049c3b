"""Fig. 9 as a curve: one body's goal approach over a fine sigma axis on the physics and
ASM cores in one loop (``goal.trial.asm_trial``, the graph's trials bit for bit), with
the reading a ``hopper-demo --params`` file gives (the sim's model file and goal, the
ASM's values, the noise gain among them). Every trial is kept as it ends
(``DIR/curve_trials.jsonl``: a stopped curve resumes re-running nothing).

The curve steers nothing: it is drawn for a body and gain already fixed, on the trials
``0..N-1`` of each sigma (``trial_seed(sigma, t)``, the campaign's numbering).
"""

from __future__ import annotations

import csv
import math
from pathlib import Path

import numpy as np

from hopper_sim.analysis.goal_score import sigma_stats
from hopper_sim.common.paper import PAPER_SIGMAS as SIGMAS
from hopper_sim.common.seeds import trial_seed
from hopper_sim.science.goal.evaluate import trial_task
from hopper_sim.science.goal.store import TrialStore, executor, run_tasks
from hopper_sim.science.reading import reading

SUMMARY_FIELDS = ("unstable", "mean_distance_m", "min_distance_m", "final_distance_m", "switches")


def reuse(store: TrialStore, label: str, keys: list[tuple], summary: Path) -> int:
    """Take the rows of a campaign's ``summary.csv`` whose sigma and seed are among
    ``keys`` as done (the graph's trials are the core loop's bit for bit; the CSV's
    figures are to 6 digits); how many were taken."""
    wanted, taken = set(keys), 0
    for r in csv.DictReader(open(summary)):
        k = (label, "trial", float(r["sigma"]), int(r["seed"]))
        if k in wanted and k not in store.rows:
            figures = {f: float(r[f]) for f in SUMMARY_FIELDS}
            store.put({"cid": label, "kind": "trial", "sigma": k[2], "seed": k[3],
                       "source": str(summary), **figures})  # fmt: skip
            taken += 1
    return taken


def run(out: Path, params_file: Path | None, sigmas, trials: int, duration_s: float,
        jobs: int, scheduler: str | None = None, summary: Path | None = None,
        ) -> tuple[str, list[dict], dict]:  # fmt: skip
    """Every (sigma, trial) of the curve not in ``out``'s store yet (nor in ``summary``,
    a campaign's summary.csv of the same reading); the label, rows and ASM overrides."""
    label, body, goal, asm = reading(params_file)
    out.mkdir(parents=True, exist_ok=True)
    store = TrialStore(out / "curve_trials.jsonl")
    keys = [
        (label, "trial", float(s), trial_seed(float(s), t)) for s in sigmas for t in range(trials)
    ]
    if summary:
        reuse(store, label, keys, summary)
    tasks = {k: (trial_task, (body, k[2], k[3], goal, duration_s, asm or None)) for k in keys}
    with executor(jobs, scheduler) as pool:
        run_tasks(pool, tasks, store)
    return label, [store.rows[k] for k in keys], asm


def table(rows: list[dict]) -> list[dict]:
    """Per sigma: trials, average and minimum distance with standard errors (m), median
    switches (``goal_score.sigma_stats``), unstable share."""
    unstable: dict[float, list[int]] = {}
    for r in rows:
        unstable.setdefault(float(r["sigma"]), []).append(int(r["unstable"]))
    return [
        {"sigma": s, "trials": st.trials, "avg_m": st.avg_m, "avg_se_m": st.avg_se_m,
         "min_m": st.min_m, "min_se_m": st.min_se_m, "switches_median": st.switches_median,
         "unstable_share": float(np.mean(unstable[s]))}
        for s, st in sigma_stats(rows).items()
    ]  # fmt: skip


def optimum(tab: list[dict], key: str, draws: int = 2000, seed: int = 0) -> tuple[float, float]:
    """Where the curve ``key`` (avg_m or min_m) is lowest, and the spread of that sigma:
    the standard deviation of the argmin over ``draws`` parametric redraws of every point
    from its mean and standard error."""
    sig = np.array([r["sigma"] for r in tab])
    mean = np.array([r[key] for r in tab])
    se = np.array([r[f"{key[:-2]}_se_m"] for r in tab])
    rng = np.random.default_rng(seed)
    picks = sig[np.argmin(mean + se * rng.standard_normal((draws, len(sig))), axis=1)]
    return float(sig[np.argmin(mean)]), float(np.std(picks))


def draw(ax, tab: list[dict], key: str, label: str, color: str,
         paper=SIGMAS) -> None:  # fmt: skip
    """The curve ``key`` (avg_m or min_m) of ``tab`` (``table``'s rows) on ``ax``, mean +-
    standard error, the paper's four sigmas (``paper``) as open squares."""
    sig = np.array([r["sigma"] for r in tab])
    m = np.array([r[key] for r in tab])
    se = np.array([r[f"{key[:-2]}_se_m"] for r in tab])
    ax.errorbar(sig, m, yerr=se, color=color, marker="o", ms=3, capsize=2, label=label)
    on = np.isin(sig, paper)
    ax.plot(sig[on], m[on], "s", color=color, ms=8, mfc="none")


def sigma_axis(ax, gain: float) -> None:
    """The start distance as a line, and the sigma axis labelled as a reading through
    the noise gain ``gain``."""
    ax.axhline(math.sqrt(2.0), color="0.6", ls=":", lw=1, label="start distance")
    ax.set_xlabel(f"sigma (the paper's unit; eps std = {gain:g} x sigma: a reading)")


def plot(path: Path, tab: list[dict], gain: float) -> None:
    """Average and minimum distance (mean +- standard error) over sigma, the paper's four
    sigmas marked; the axis is the paper's sigma under the noise gain ``gain``."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7.0, 4.2))
    for key, label, c in (("avg_m", "average distance", "C0"), ("min_m", "minimum distance", "C1")):
        draw(ax, tab, key, label, c)
    sigma_axis(ax, gain)
    ax.set_ylabel("distance to the goal (m)")
    ax.set_title(f"Fig. 9 as a curve ({tab[0]['trials']} trials a point; squares: Sec. 4.2)")
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def default_gain() -> float:
    """asm_node.yaml's noise gain."""
    from hopper_asm.asm_params import asm_params

    return float(asm_params()["noise_gain"])
