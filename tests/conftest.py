"""Shared fixtures: every test graph gets its own ROS domain, real child processes,
deadline-based waits, and a teardown that ends every child by pid."""

from __future__ import annotations

import os
import time
from pathlib import Path

import pytest

# tests/ is on the import path (pyproject: [tool.pytest.ini_options] pythonpath), so the
# test modules import the helpers beside this file (ros_helpers, process_helpers).
REPO = Path(__file__).resolve().parents[1]
os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"  # before any graph starts
os.environ.pop("ROS_DOMAIN_ID", None)  # hopper-demo would take the shell's: graphs lease theirs

from hopper_sim.launch.graph import Graph  # noqa: E402


@pytest.fixture
def graph(tmp_path):
    """A node graph on a leased domain id; all its processes are stopped afterwards."""
    g = Graph(log_dir=tmp_path / "logs")
    try:
        yield g
    finally:
        g.stop()
        survivors = [n.name for n in g.nodes if n.popen.poll() is None]
        assert not survivors, f"processes left running: {survivors}"


@pytest.fixture
def ros(graph):
    """An rclpy context and node in the test process, on the graph's domain."""
    from ros_helpers import TestParticipant

    p = TestParticipant(graph.domain_id)
    try:
        yield p
    finally:
        p.close()


def wait_for(predicate, timeout_s: float, what: str, poll_s: float = 0.02):
    """Wait for ``predicate()`` to be truthy; fail the test naming ``what`` at the deadline."""
    deadline = time.monotonic() + timeout_s
    while True:
        value = predicate()
        if value:
            return value
        if time.monotonic() > deadline:
            pytest.fail(f"timed out after {timeout_s} s waiting for {what}")
        time.sleep(poll_s)
