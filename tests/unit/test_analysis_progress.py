"""hopper-analyze over a directory: a bar of the bags read on a terminal, quiet into a
pipe (tqdm's disable=None), the same bags either way."""

from __future__ import annotations

import io
import sys
from pathlib import Path

from hopper_sim.analysis.campaign_analysis import _reading


def test_the_bags_read_are_the_same_with_or_without_the_bar(capsys):
    bags = [Path("a"), Path("b"), Path("c")]
    assert _reading(bags, False) is bags
    assert list(_reading(bags, True)) == bags
    assert "reading bags" not in capsys.readouterr().err  # stderr is no terminal here


class Terminal(io.StringIO):
    """stderr as a terminal would be: tqdm's disable=None asks isatty()."""

    def isatty(self) -> bool:
        return True


def test_the_bar_shows_on_a_terminal(monkeypatch):
    err = Terminal()
    monkeypatch.setattr(sys, "stderr", err)
    list(_reading([Path("a"), Path("b")], True))
    assert "reading bags" in err.getvalue() and "2/2" in err.getvalue()
