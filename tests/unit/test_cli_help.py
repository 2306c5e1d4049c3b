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


def cli_modules() -> list[Path]:
    """The files of every console script's entry, run_demo.py and steering's."""
    files = {REPO / "run_demo.py", REPO / "hopper_sim" / "science" / "steering.py"}
    for target in SCRIPTS.values():
        files.add(REPO / (target.split(":")[0].replace(".", "/") + ".py"))
    return sorted(files)


MAX_FUNCTION_LINES = 60


@pytest.mark.parametrize("path", cli_modules(), ids=lambda p: p.name)
def test_no_function_of_a_command_line_is_longer_than_60_lines(path):
    import ast

    tree = ast.parse(path.read_text())
    long = [
        f"{n.name} ({n.end_lineno - n.lineno + 1} lines)"
        for n in ast.walk(tree)
        if isinstance(n, (ast.FunctionDef, ast.AsyncFunctionDef))
        and n.end_lineno - n.lineno + 1 > MAX_FUNCTION_LINES
    ]
    assert not long, f"{path.name}: {', '.join(long)}"
