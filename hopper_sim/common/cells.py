"""The project's CSV cells: one formatter for every table the code writes."""

from __future__ import annotations


def cell(v):
    """A CSV cell of ``v``: a float to 6 significant digits (``.6g``), anything else as
    it is (the csv module writes it)."""
    return f"{v:.6g}" if isinstance(v, float) else v


def write_rows(path, rows: list[dict], columns: list[str] | None = None, extra="raise") -> None:
    """``rows`` as a CSV at ``path``, every cell ``cell``'s: a header of ``columns`` (by
    default the first row's keys), a key of a row not among them an error (``extra``
    "ignore": left out), a column a row lacks an empty cell."""
    import csv

    with open(path, "w", newline="") as f:
        w = csv.DictWriter(f, columns or list(rows[0]), extrasaction=extra)
        w.writeheader()
        w.writerows({k: cell(v) for k, v in r.items()} for r in rows)
