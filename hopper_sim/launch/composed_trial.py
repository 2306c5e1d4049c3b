"""One trial's nodes composed into one process and one executor, as ROS 2 composition
does, with intra-process delivery between them (``ros.intra_process``).

Run as ``hopper-composed`` (``launch/composed.py``) and by a campaign's worker
(``launch/composed_worker.py``).

The nodes are the same classes as in the multi-process graph, with the same parameter
files; the same seeds give the same messages, byte for byte, but the recorder's live
metrics (tests/graph/test_composition.py). The simulator
is built first (its publishers exist when the others look for them), the recorder last;
the trial starts once the recorder has subscribed to every topic the composition
publishes that it records. Exit codes as the nodes': 0, 2 a bad parameter, 3 an
incomplete graph at start, 4 the trial failed, 5 the bag could not be written. SIGINT /
SIGTERM end the trial; everything delivered is in the bag (nothing is queued in the
middleware between the composed nodes).
"""

from __future__ import annotations

import importlib
import math
import time
from dataclasses import dataclass, field

import rclpy
from rclpy.executors import ExternalShutdownException

from hopper_sim.common import contract
from hopper_sim.common.cli import OneLineParser
from hopper_sim.ros.intra_process import IntraProcess
from hopper_sim.ros.node_main import exit_code

PROG = "hopper-composed"


def node_classes() -> dict:
    """The composable roles and their node classes, as ``contract.ROLES`` names them
    (imported here: they import rclpy)."""
    roles = (contract.ROLES[r] for r in contract.COMPOSABLE_ROLES)
    return {r.role: getattr(importlib.import_module(r.module), r.node_class) for r in roles}


def parse_roles(argv: list[str]) -> list[str]:
    ap = OneLineParser(prog=PROG, description=__doc__.split("\n\n")[0])
    ap.add_argument("--nodes", required=True, help="comma list of roles, sim among them")
    roles = [r.strip() for r in ap.parse_args(argv).nodes.split(",") if r.strip()]
    known = set(contract.COMPOSABLE_ROLES)
    controllers = [r for r in roles if r in contract.CONTROLLER_ROLES]
    # Exactly one controller: nothing outside the process can drive a composed topic.
    if (
        "sim" not in roles
        or not set(roles) <= known
        or len(controllers) != 1
        or len(set(roles)) != len(roles)
    ):
        ap.error(
            f"--nodes {','.join(roles)}: sim, one controller "
            f"({' or '.join(contract.CONTROLLER_ROLES)}) and optionally the recorder, each once"
        )
    return roles


def wait_for_recorder(sim, recorder, intra: IntraProcess, timeout_s: float) -> None:
    """Until the recorder has subscribed to every composed topic it records (its
    discovery runs on a timer of the shared executor)."""
    deadline = time.monotonic() + timeout_s
    while True:
        missing = sorted(
            t for t in intra.publishers if recorder.wanted(t) and t not in recorder.subs
        )
        if not missing:
            return
        if not rclpy.ok():
            raise ExternalShutdownException
        if time.monotonic() > deadline:
            raise TimeoutError(f"the recorder did not subscribe to {', '.join(missing)}")
        sim.executor_.spin_once(timeout_sec=0.05)


@dataclass
class Tap:
    """What a process running one trial after another (``launch.composed_worker``) takes
    from each, besides its bag: the bytes the recorder wrote of the ``keep`` topics
    (``RecorderCore.keep``; the trial's summary, read without the bag), the bag's custom
    data, and the wall times of its phases (s; ``loop_start`` on ``time.monotonic``)."""

    keep: frozenset[str] = frozenset()
    kept: list = field(default_factory=list)
    custom: dict = field(default_factory=dict)
    settle_s: float = math.nan  # the simulator's quasi-static settle, before t = 0
    loop_start: float | None = None  # the trial loop's start (None: it never started)
    loop_s: float = math.nan  # the trial loop
    domain_id: int | None = None  # the ROS domain its context was made on


def run(roles: list[str], tap: Tap | None = None) -> int:
    """The trial of ``roles`` in this process, on rclpy's default context (made by the
    caller, shut down here): its exit code; ``tap`` gets what it asks for (``Tap``)."""
    intra = IntraProcess(contract.GRAPH_TOPICS)
    nodes: dict = {}

    def body() -> int:
        try:
            return build_and_run(roles, intra, nodes, tap)
        except Exception:
            if rclpy.ok():
                raise
            return contract.ExitCode.OK  # a signal shut the context down as a message went out

    code = contract.ExitCode.FAILURE  # an unexpected error: its traceback, after the close
    try:
        code = exit_code(contract.COMPOSED_PROCESS, body)
    finally:
        if tap is not None and "sim" in nodes:  # before close lets go of the nodes
            loop = nodes["sim"].loop
            tap.loop_start, tap.loop_s = loop.started_at, loop.trial_wall_s
        code = close(nodes, code, intra)
    return code


def build_and_run(roles: list[str], intra: IntraProcess, nodes: dict, tap: Tap | None) -> int:
    """Make the nodes into ``nodes`` (the simulator first, the recorder last), share the
    simulator's executor, wait for the recorder, run the trial: its exit code."""
    classes = node_classes()
    order = ["sim", *[r for r in roles if r not in ("sim", "recorder")]]
    order += ["recorder"] if "recorder" in roles else []
    for role in order:
        nodes[role] = classes[role](intra=intra)
    sim = nodes["sim"]
    if tap is not None:
        tap.settle_s = sim.sim.settle_wall_s
        if "recorder" in nodes:  # set before the first batch is written
            core = nodes["recorder"].core
            core.keep, tap.kept = tap.keep, core.kept
            tap.custom = dict(core.writer.custom_data)
    for role in order[1:]:
        sim.executor_.add_node(nodes[role])
    if "recorder" in nodes:
        recorder = nodes["recorder"]
        wait_for_recorder(sim, recorder, intra, sim.p["startup_timeout_s"])
        sim.halt = lambda: "the recorder could not write the bag" if recorder.write_error else ""
    return sim.run() or contract.ExitCode.OK


def close(nodes: dict, code: int, intra: IntraProcess) -> int:
    """What was published before the stop into the bag, then the simulator, the
    controller, the recorder last (it closes the bag); the exit code."""
    intra.closed = True
    recorder = nodes.pop("recorder", None)
    try:
        intra.flush()
        sim = nodes.pop("sim", None)
        for node in nodes.values():
            node.destroy_node()
        if sim is not None:
            sim.close()
    finally:
        if recorder is not None:
            code = recorder.close() or code  # on a write error: its one line, exit 5
        rclpy.try_shutdown()
    return code
