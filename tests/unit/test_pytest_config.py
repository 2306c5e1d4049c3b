"""The test run's own configuration: sessions that run at once (two developers, a test
module under the CPU lock beside quick unit tests) never remove each other's tmp_path."""

from __future__ import annotations

import subprocess
import sys
import tomllib

from conftest import REPO, wait_for

SESSION = """
import time
from pathlib import Path

def test_holds(tmp_path):
    (tmp_path / "mine").write_text("x")
    Path({started!r}).write_text(str(tmp_path))
    deadline = time.monotonic() + 60
    while not Path({done!r}).exists() and time.monotonic() < deadline:
        time.sleep(0.05)
    assert (tmp_path / "mine").exists(), "removed by another session"

def test_quick(tmp_path):
    assert tmp_path.is_dir()
"""


def test_the_retention_policy_keeps_sessions_apart():
    """pytest's "none" keeps 0 sessions: it takes no lock on its own directory, and its
    cleanup at exit removes every numbered one, the running sessions' included (a noise
    sweep's run directories vanished under its campaign so)."""
    ini = tomllib.loads((REPO / "pyproject.toml").read_text())["tool"]["pytest"]["ini_options"]
    assert ini["tmp_path_retention_policy"] != "none"


def test_a_session_that_ends_leaves_a_running_one_its_directory(tmp_path):
    """Two sessions under the project's configuration: the second ends while the first
    runs; the first's tmp_path is still there. (Under "none" the first fails.)"""
    started, done = tmp_path / "started", tmp_path / "done"
    work = tmp_path / "work"
    work.mkdir()
    (work / "test_session.py").write_text(SESSION.format(started=str(started), done=str(done)))
    base = [sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", "-c",
            str(REPO / "pyproject.toml"), "--rootdir", str(work)]  # fmt: skip
    session = str(work / "test_session.py")
    first = subprocess.Popen([*base, session, "-k", "holds"], stdout=subprocess.PIPE,
                             stderr=subprocess.STDOUT, text=True)  # fmt: skip
    try:
        wait_for(started.exists, 60, "the first session's test")
        second = subprocess.run([*base, session, "-k", "quick"], capture_output=True,
                                text=True, timeout=120)  # fmt: skip
        assert second.returncode == 0, second.stdout
    finally:
        done.write_text("")
        out, _ = first.communicate(timeout=120)
    assert first.returncode == 0, out
