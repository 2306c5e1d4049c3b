"""The goal search's tables: the columns of ``evaluations.csv`` (and of the scores and
the screen), its cells (the searched values to the last bit), and a swept candidate's
``summary_<name>.csv`` with its Fig. 9."""

from __future__ import annotations

from pathlib import Path

from hopper_sim.analysis.goal_score import TERMS
from hopper_sim.common.cells import cell, write_rows
from hopper_sim.common.paper import PAPER_SIGMAS as SIGMAS
from hopper_sim.science.calibration.statements import NOMINAL_FIGURES
from hopper_sim.science.goal.trial import PROXY_KEYS

PROXIES = (*NOMINAL_FIGURES, *PROXY_KEYS)  # the statements' figures, then the screen's
SUMMARY = ["sigma", "seed", "unstable", "mean_distance_m", "min_distance_m",
           "final_distance_m", "switches"]  # fmt: skip


def figures(sigmas=SIGMAS) -> list[str]:
    """The per-sigma columns of a sweep's score: average and minimum distance (m) at each
    of ``sigmas``, then the median switches at each."""
    dist = [f"{k}_{s:g}_m" for s in sigmas for k in ("avg", "min")]
    return dist + [f"switches_{s:g}" for s in sigmas]


def columns(names: list[str], sigmas=SIGMAS) -> list[str]:
    """The columns of an evaluations CSV of searched ``names`` over ``sigmas``."""
    return ["generation", "index", "cid", *names, "facing_rad", "objective", "goal_total",
            "holds", "statements", *TERMS, *figures(sigmas), *PROXIES, "note"]  # fmt: skip


def csv_row(row: dict, exact=()) -> dict:
    """A row's cells: the ``exact`` columns (the searched values) to the last bit, so that
    a candidate read back is the body that ran; other floats to 6 digits."""
    return {k: repr(v) if k in exact and isinstance(v, float) else cell(v) for k, v in row.items()}


def append_rows(path: Path, cols: list[str], rows: list[dict], generation: int, exact=()) -> None:
    """Rows appended to a CSV (header first), the ``exact`` columns to the last bit."""
    cells = [
        csv_row({"generation": generation, "index": i, **r}, exact) for i, r in enumerate(rows)
    ]
    write_rows(path, cells, cols, extra="ignore", append=True)


def write_sweep(d: Path, name: str, trials: list[dict]) -> None:
    """A sweep's trials as ``summary_<name>.csv`` and its Fig. 9 ``fig9_<name>.png`` in d."""
    from hopper_sim.analysis.figures import fig_noise

    d.mkdir(parents=True, exist_ok=True)
    write_rows(d / f"summary_{name}.csv", trials, SUMMARY, extra="ignore")
    fig_noise(trials, d / f"fig9_{name}.png")
