"""Every console script of pyproject.toml answers ``--help`` with its usage and exit 0,
names itself as installed, prints no banner, and shows every option's default."""

from __future__ import annotations

import argparse
import importlib
import subprocess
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


def _help_of(name: str) -> subprocess.CompletedProcess:
    """``NAME --help`` as a process of its own (the banner of a C extension is written to
    the process's stdout, past Python's), ``argv[0]`` not the program's name."""
    module, func = SCRIPTS[name].split(":")
    code = f"import sys; from {module} import {func} as main; sys.exit(main())"
    return subprocess.run(
        [sys.executable, "-c", code, "--help"], capture_output=True, text=True, timeout=120
    )


def test_every_help_names_the_installed_program_and_prints_no_banner():
    """Every console script: ``--help`` exits 0, its usage names the program as
    pyproject.toml installs it (not run_demo, not its module), and no pybullet build
    banner comes with it."""
    wrong = {}
    for name in sorted(SCRIPTS):
        done = _help_of(name)
        if done.returncode != 0 or not done.stdout.startswith(f"usage: {name} "):
            wrong[name] = (done.returncode, done.stdout[:60], done.stderr[-200:])
        elif "pybullet build time" in done.stdout + done.stderr:
            wrong[name] = "pybullet build banner"
    assert not wrong, wrong


def _parsers(parser: argparse.ArgumentParser):
    """``parser`` and its verbs' parsers (``hopper-bag info``...)."""
    yield parser
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for sub in dict.fromkeys(action.choices.values()):
                yield from _parsers(sub)


@pytest.mark.parametrize("name", sorted(SCRIPTS))
def test_every_option_has_help_and_shows_its_default(name, monkeypatch, capsys):
    """Each option and argument (of each verb) has a help text, and each option that has
    a default says it there: the shared parser's formatter
    (``common.cli.DefaultsHelpFormatter``) or its own words."""
    seen = []
    original = argparse.ArgumentParser.parse_known_args

    def recording(self, *args, **kwargs):
        seen.append(self)
        return original(self, *args, **kwargs)

    monkeypatch.setattr(argparse.ArgumentParser, "parse_known_args", recording)
    module, func = SCRIPTS[name].split(":")
    monkeypatch.setattr(sys, "argv", [name, "--help"])
    with pytest.raises(SystemExit):
        getattr(importlib.import_module(module), func)()
    capsys.readouterr()
    silent, untold = [], []
    for parser in _parsers(seen[0]):
        formatter = parser._get_formatter()
        for action in parser._actions:
            if not action.help and not isinstance(action, argparse._SubParsersAction):
                untold.append(f"{parser.prog} {action.option_strings or action.dest}")
            has_default = action.default not in (None, False, [], argparse.SUPPRESS)
            if action.option_strings and has_default and action.help is not argparse.SUPPRESS:
                text = formatter._expand_help(action) if action.help else ""
                if "default" not in text:
                    silent.append(f"{parser.prog} {action.option_strings[0]}")
    assert not untold, f"no help text: {untold}"
    assert not silent, f"a default not shown: {silent}"
