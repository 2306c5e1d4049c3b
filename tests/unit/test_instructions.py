"""Counting instructions under callgrind (hopper_sim.bench.instructions): every
process of a tree counted, large copies counted as the vector moves they are, the
difference over sim time, and the bench's refusals before anything runs."""

from __future__ import annotations

import subprocess
import sys

import pytest

from hopper_sim.bench import instructions
from hopper_sim.bench.instructions import (
    PLUGIN_FN,
    STEP_FN,
    Counts,
    _inclusive,
    callgrind_prefix,
    per_sim_s,
    read_counts,
)

needs_valgrind = pytest.mark.skipif(
    bool(instructions.missing_tools()), reason="valgrind is not installed"
)

# lines of `callgrind_annotate --inclusive=yes` on a run of the core (this machine)
ANNOTATED = """\
9,037,611,710 (100.0%)  PROGRAM TOTALS
 4,648,502,596 (51.44%)  /io/dev/bullet3/examples/pybullet/pybullet.c:pybullet_stepSimulation [/x/pybullet.so]
 1,057,413,189 ( 9.93%)  ???:preTickPluginCallback_hopper_step [/x/hopper_step_plugin.so]
    40,061,595 ( 0.44%)  /io/dev/bullet3/examples/pybullet/pybullet.c:pybullet_getLinkState [/x/pybullet.so]
"""  # noqa: E501


def test_per_sim_s_is_the_difference_over_the_difference_in_sim_time():
    short, long = Counts(5_000, 1_200, 400), Counts(11_000, 3_000, 1_000)
    assert per_sim_s(short, long, 2.0, 8.0) == Counts(1_000, 300, 100)
    with pytest.raises(ValueError, match="not longer"):
        per_sim_s(short, long, 8.0, 8.0)


def test_a_functions_inclusive_count_is_read_from_its_own_line():
    assert _inclusive(ANNOTATED, STEP_FN) == 4_648_502_596
    assert _inclusive(ANNOTATED, PLUGIN_FN) == 1_057_413_189
    assert _inclusive(ANNOTATED, "pybullet_getLinkState") == 40_061_595
    assert _inclusive(ANNOTATED, "pybullet_resetSimulation") == 0


def _count(tmp_path, name: str, code: str, rep_movsb: bool = False) -> int:
    """Instructions of ``python -c code`` and its children, as the bench counts them (or
    with glibc's copies left to ``rep movsb``)."""
    out = tmp_path / name
    out.mkdir()
    prefix = callgrind_prefix(out)
    if rep_movsb:
        prefix = prefix[prefix.index("valgrind") :]
    subprocess.run([*prefix, sys.executable, "-c", code], check=True, capture_output=True,
                   timeout=120)  # fmt: skip
    return read_counts(out).total


@needs_valgrind
def test_every_process_of_a_tree_is_counted(tmp_path):
    work = "sum(range(300_000))"
    alone = _count(tmp_path, "alone", work)
    nothing = _count(tmp_path, "nothing", "pass")
    spawn = f"import subprocess, sys; subprocess.run([sys.executable, '-c', {work!r}], check=True)"
    tree = _count(tmp_path, "tree", spawn)
    assert len(list((tmp_path / "tree").glob("callgrind.*.out"))) == 2
    # the child's work and a second interpreter's start and stop, at the least
    assert tree > alone + nothing * 0.9, (tree, alone, nothing)


@needs_valgrind
def test_large_copies_are_counted_as_vector_moves_not_byte_by_byte(tmp_path):
    """PyBullet copies a 30 KiB struct for each state request: glibc's ``rep movsb``
    would count ~1 instruction a byte (~33,000 a copy seen), its vector moves ~5,000."""
    copies = "b = bytearray(30720)\nfor _ in range(2000):\n    bytes(b)"
    as_bytes = _count(tmp_path, "rep_movsb", copies, rep_movsb=True)
    as_vectors = _count(tmp_path, "vectors", copies)
    assert (as_bytes - as_vectors) / 2000 > 15_000, (as_bytes, as_vectors)


@pytest.mark.parametrize(
    "runs, says",
    [("8,2", "0 < short < long"), ("x", "two sim durations"), ("0,8", "0 < short < long"),
     ("2,8,9", "two sim durations"), ("2,inf", "finite number")],
)  # fmt: skip
def test_the_bench_refuses_bad_instruction_runs_in_one_line(runs, says, capsys, tmp_path,
                                                            monkeypatch):  # fmt: skip
    from hopper_sim.bench.bench import main

    monkeypatch.chdir(tmp_path)
    with pytest.raises(SystemExit) as stop:
        main(["--instructions", "--instructions-runs", runs])
    assert stop.value.code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and says in err[0], err
    assert list(tmp_path.iterdir()) == []


def test_the_bench_says_in_one_line_when_valgrind_is_missing(capsys, monkeypatch):
    from hopper_sim.bench.bench import main

    monkeypatch.setattr(instructions.shutil, "which", lambda tool: None)
    with pytest.raises(SystemExit) as stop:
        main(["--instructions"])
    assert stop.value.code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "valgrind and callgrind_annotate" in err[0], err
