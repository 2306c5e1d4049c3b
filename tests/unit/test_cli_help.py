"""Every console script of pyproject.toml answers ``--help`` with its usage and exit 0."""

from __future__ import annotations

import importlib
import sys
import tomllib
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
SCRIPTS = tomllib.loads((REPO / "pyproject.toml").read_text())["project"]["scripts"]


@pytest.mark.parametrize("name", sorted(SCRIPTS))
def test_help_prints_the_usage_and_exits_0(name, monkeypatch, capsys):
    module, func = SCRIPTS[name].split(":")
    main = getattr(importlib.import_module(module), func)
    monkeypatch.setattr(sys, "argv", [name, "--help"])
    with pytest.raises(SystemExit) as e:
        main()
    out = capsys.readouterr()
    assert e.value.code == 0, out.err
    assert "usage:" in out.out and "Traceback" not in out.err


def test_run_demo_help_prints_the_usage(monkeypatch, capsys):
    monkeypatch.syspath_prepend(str(REPO))
    run_demo = importlib.import_module("run_demo")
    monkeypatch.setattr(sys, "argv", ["run_demo.py", "--help"])
    with pytest.raises(SystemExit) as e:
        run_demo.main()
    assert e.value.code == 0 and "usage:" in capsys.readouterr().out
