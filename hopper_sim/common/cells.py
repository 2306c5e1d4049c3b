"""The project's CSV cells: one formatter for every table the code writes."""

from __future__ import annotations


def cell(v):
    """A CSV cell of ``v``: a float to 6 significant digits (``.6g``), anything else as
    it is (the csv module writes it)."""
    return f"{v:.6g}" if isinstance(v, float) else v
