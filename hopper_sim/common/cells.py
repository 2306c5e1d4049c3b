"""The project's CSV cells: one formatter for every table the code writes."""

from __future__ import annotations

from pathlib import Path


def cell(v):
    """A CSV cell of ``v``: a float to 6 significant digits (``.6g``), anything else as
    it is (the csv module writes it)."""
    return f"{v:.6g}" if isinstance(v, float) else v


def as_is(v):
    """A CSV cell as the csv module writes ``v`` (a float's repr): the tables whose
    committed copies in results/ were written so."""
    return v


def write_rows(
    path,
    rows: list[dict],
    columns: list[str] | None = None,
    extra="raise",
    append: bool = False,
    as_cell=cell,
) -> None:
    """``rows`` as a CSV at ``path``, every cell ``as_cell``'s (``cell``'s by default): a
    header of ``columns`` (by default the first row's keys), a key of a row not among them
    an error (``extra`` "ignore": left out), a column a row lacks an empty cell.
    ``append``: the rows added at the end of the file, the header only where it is new."""
    import csv

    new = not (append and Path(path).exists())
    with open(path, "a" if append else "w", newline="") as f:
        w = csv.DictWriter(f, columns or list(rows[0]), extrasaction=extra)
        if new:
            w.writeheader()
        w.writerows({k: as_cell(v) for k, v in r.items()} for r in rows)
