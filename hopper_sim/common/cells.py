"""The project's CSV cells: one formatter for every table the code writes."""

from __future__ import annotations


def cell(v):
    """A CSV cell of ``v``: a float to 6 significant digits (``.6g``), anything else as
    it is (the csv module writes it)."""
    return f"{v:.6g}" if isinstance(v, float) else v


def write_rows(path, rows: list[dict]) -> None:
    """``rows`` (dicts of the same keys, in order) as a CSV at ``path``, a header of the
    first row's keys, every cell ``cell``'s."""
    import csv

    with open(path, "w", newline="") as f:
        w = csv.DictWriter(f, list(rows[0]))
        w.writeheader()
        w.writerows({k: cell(v) for k, v in r.items()} for r in rows)
