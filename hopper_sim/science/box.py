"""The box a CMA-ES search runs in: the searched names, their ranges, the unit cube the
optimiser sees, and its state saved whole (what ``--resume`` reads). The calibration and
the goal search both search this way."""

from __future__ import annotations

import pickle
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from cmaes import CMA


@dataclass
class Box:
    """Searched ``names`` and their ranges ``lo`` .. ``hi`` (the values' own units)."""

    names: list[str]
    lo: np.ndarray
    hi: np.ndarray

    @classmethod
    def of(cls, search: dict, fixed=()) -> Box:
        """The box of a config's ``search`` mapping (name -> [lo, hi]), less the names in
        ``fixed`` (values a reading holds)."""
        names = [k for k in search if k not in fixed]
        lo = np.array([search[k][0] for k in names], float)
        hi = np.array([search[k][1] for k in names], float)
        return cls(names, lo, hi)

    def values(self, u) -> dict[str, float]:
        """The searched values of a point ``u`` of the unit cube."""
        x = self.lo + np.asarray(u) * (self.hi - self.lo)
        return {k: float(v) for k, v in zip(self.names, x, strict=True)}

    def unit(self, x: dict) -> np.ndarray:
        """Searched values ``x`` as a point of the unit cube (outside it where they lie
        outside the box)."""
        return (np.array([x[k] for k in self.names]) - self.lo) / (self.hi - self.lo)

    def optimiser(self, start: dict, optimizer: dict, seed: int) -> CMA:
        """CMA-ES on the unit cube from ``start`` (searched values, clipped into the box),
        step ``optimizer['sigma0']`` (unit-cube lengths), ``optimizer['population']``
        candidates a generation, seeded with ``seed``."""
        return CMA(
            mean=np.clip(self.unit(start), 0.0, 1.0),
            sigma=optimizer["sigma0"],
            bounds=np.array([[0.0, 1.0]] * len(self.names)),
            seed=seed,
            population_size=optimizer["population"],
        )


def save_state(path: Path, state: dict) -> None:
    """A search's state pickled to ``path`` through a temporary file: a kill while
    writing leaves the last state whole (what ``--resume`` reads)."""
    tmp = path.with_suffix(".tmp")
    with open(tmp, "wb") as f:
        pickle.dump(state, f)
    tmp.replace(path)
