"""The ladder's runs, tables and figure: every (sigma, gain, trial) of the band and the
map of ``config/noise_scale.yaml`` on worker processes, each kept as it ends
(``DIR/ladder_trials.jsonl``: a stopped run resumes re-running nothing)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from hopper_sim.common.cells import as_is, write_rows
from hopper_sim.science.goal.store import TrialStore, executor, run_tasks
from hopper_sim.science.noise import ladder as ld

KIND = "ladder"


def key(sigma: float, gain: float, trial: int) -> tuple:
    """The store's key of one ladder trial (the gain in the candidate-id slot)."""
    return (f"gain{gain:g}", KIND, float(sigma), int(trial))


def tasks(cfg: dict) -> dict[tuple, tuple]:
    """Every trial of the band (the four sigmas x every band gain x every trial) and of
    the map (its sigmas x gains x its first trials), once each."""
    c = cfg["ladder"]
    args = (float(c["distance_m"]), float(c["duration_s"]))
    out = {}
    for g in ld.grid(c["band_gains"]):
        for s in ld.ladder_sigmas(c):
            for t in c["trials"]:
                out[key(s, g, t)] = (ld.trial_row, (s, g, t, *args))
    for g in ld.grid(c["map_gains"]):
        for s in ld.grid(c["map_sigmas"]):
            for t in c["trials"][: c["map_trials"]]:
                out[key(s, g, t)] = (ld.trial_row, (s, g, t, *args))
    return out


def run(out: Path, cfg: dict, jobs: int, scheduler: str | None = None) -> TrialStore:
    """Run what ``out``'s store lacks; the store."""
    out.mkdir(parents=True, exist_ok=True)
    store = TrialStore(out / "ladder_trials.jsonl")
    with executor(jobs, scheduler) as pool:
        run_tasks(pool, tasks(cfg), store)
    return store


def rows_of(store: TrialStore, sigma: float, gain: float, trials) -> list[dict]:
    return [store.rows[key(sigma, gain, t)] for t in trials]


def verdicts(store: TrialStore, cfg: dict) -> dict[float, dict]:
    """Per band gain: each statement's verdict and the medians it rests on."""
    c = cfg["ladder"]
    out = {}
    for g in ld.grid(c["band_gains"]):
        rows = [r for s in ld.ladder_sigmas(c) for r in rows_of(store, s, g, c["trials"])]
        v = ld.holds(rows, c)
        for s in ld.ladder_sigmas(c):
            trial_rows = rows_of(store, s, g, c["trials"])
            v[f"switches_{s:g}"] = float(np.median([r["switches"] for r in trial_rows]))
            v[f"reached_{s:g}"] = float(np.mean([r["reached_second"] for r in trial_rows]))
        out[g] = v
    return out


def write_band(path: Path, verdicts_by_gain: dict[float, dict]) -> None:
    """One row per band gain: the statements (1 holds, 0 not) and their figures."""
    cols = ["gain", *ld.STATEMENTS, "all"]
    cols += [k for k in next(iter(verdicts_by_gain.values())) if k not in cols]
    rows = []
    for g, v in verdicts_by_gain.items():
        flags = {k: int(v[k]) for k in ld.STATEMENTS}
        rows.append({"gain": f"{g:g}", **v, **flags, "all": int(all(flags.values()))})
    # the csv module's cells (a float's repr): the committed ladder_band.csv was written so
    write_rows(path, rows, cols, as_cell=as_is)


def map_table(store: TrialStore, cfg: dict) -> list[dict]:
    """Per (sigma, gain) of the map: median switches, the share of trials reaching the
    second well, the largest omega (rad/s)."""
    c = cfg["ladder"]
    trials = c["trials"][: c["map_trials"]]
    out = []
    for g in ld.grid(c["map_gains"]):
        for s in ld.grid(c["map_sigmas"]):
            rows = rows_of(store, s, g, trials)
            out.append({
                "sigma": s, "gain": g,
                "switches_median": float(np.median([r["switches"] for r in rows])),
                "reached_share": float(np.mean([r["reached_second"] for r in rows])),
                "max_omega_rad_s": max(r["max_omega_rad_s"] for r in rows),
            })  # fmt: skip
    return out


def plot_map(path: Path, table: list[dict], bands, cfg: dict) -> None:
    """Median switches over (sigma, gain), the band's edges and the paper's four sigmas."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    sig = sorted({r["sigma"] for r in table})
    gains = sorted({r["gain"] for r in table})
    z = np.full((len(gains), len(sig)), np.nan)
    for r in table:
        z[gains.index(r["gain"]), sig.index(r["sigma"])] = r["switches_median"]
    fig, ax = plt.subplots(figsize=(7.5, 4.8))
    m = ax.pcolormesh(sig, gains, np.log10(1 + z), shading="nearest", cmap="viridis")
    fig.colorbar(m, ax=ax, label="log10(1 + median switches in 250 s)")
    for s in ld.ladder_sigmas(cfg["ladder"]):
        ax.axvline(s, color="w", lw=0.6, ls=":")
    for lo, hi in bands:
        ax.axhspan(lo, hi, color="r", alpha=0.25, lw=0)
        ax.axhline(lo, color="r", lw=1)
        ax.axhline(hi, color="r", lw=1)
    ax.set_xlabel("sigma (the paper's unit, Sec. 4.2)")
    ax.set_ylabel("noise_gain g (eps ~ N(0, (g sigma)^2))")
    ax.set_title("Fig. 8's ladder, ASM alone at d = 1.41 m; red: every statement holds")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
