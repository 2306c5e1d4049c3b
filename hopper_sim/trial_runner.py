"""Run one trial as a node graph: one process per node, on its own ROS domain (no rclpy
import here: the graph is watched from outside through the processes and their logs).

Each node gets a parameter file written into the run directory: its package YAML with
this run's overrides merged in, so the run directory documents exactly what ran.
"""

from __future__ import annotations

import copy
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import yaml

from hopper_asm.asm_params import ASM_SPECS, CONSTANT_SPECS
from hopper_sim import topics
from hopper_sim.graph import Graph
from hopper_sim.param_spec import load_ros_params_yaml, validate
from hopper_sim.recorder_params import RECORDER_SPECS, TopicFilter
from hopper_sim.robot_params import load_robot_params
from hopper_sim.sim_params import SIM_SPECS

REPO_CONFIG = {
    "sim": (
        "hopper_sim.sim_node",
        "hopper_sim",
        Path(__file__).with_name("config") / "sim_node.yaml",
        SIM_SPECS,
    ),
    "asm": (
        "hopper_asm.asm_node",
        "hopper_asm",
        Path(__file__).parents[1] / "hopper_asm" / "config" / "asm_node.yaml",
        ASM_SPECS,
    ),
    "constant": (
        "hopper_asm.constant_node",
        "hopper_constant",
        Path(__file__).parents[1] / "hopper_asm" / "config" / "constant_node.yaml",
        CONSTANT_SPECS,
    ),
    "recorder": (
        "hopper_sim.recorder_node",
        "hopper_recorder",
        Path(__file__).with_name("config") / "recorder_node.yaml",
        RECORDER_SPECS,
    ),
}
RECORDER_NODE = "hopper_recorder"
# The recorder drains what its subscriptions hold after SIGINT (recorder_node.DRAIN_MAX_S)
RECORDER_STOP_S = 15.0


@dataclass
class TrialSpec:
    run_dir: Path
    controller: str = "asm"  # asm | constant | none
    record: bool = True  # the bag is written into run_dir itself (run_dir/<name>_0.mcap)
    labels: dict[str, str] = field(default_factory=dict)  # e.g. trial index, into the bag
    overrides: dict[str, dict] = field(default_factory=dict)  # role -> {param: value}
    start_timeout_s: float = 120.0


def node_params(role: str, overrides: dict | None = None) -> dict:
    """The validated parameters a node of ``role`` would run with."""
    _module, node_name, yaml_path, specs = REPO_CONFIG[role]
    values = load_ros_params_yaml(yaml_path, node_name)
    values.update(overrides or {})
    return validate(values, specs, node_name)


def write_params(role: str, run_dir: Path, overrides: dict | None) -> Path:
    _module, node_name, _yaml, _specs = REPO_CONFIG[role]
    values = node_params(role, overrides)
    path = run_dir / "params" / f"{node_name}.yaml"
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(
        yaml.safe_dump({node_name: {"ros__parameters": copy.deepcopy(values)}}, sort_keys=False)
    )
    return path


def trial_custom_data(spec: TrialSpec, overrides: dict[str, dict]) -> str:
    """What the offline analysis needs to know of the trial, from the bag alone."""
    items = {"controller": spec.controller, **spec.labels}
    if spec.controller in ("asm", "constant"):
        p = node_params(spec.controller, overrides.get(spec.controller))
        keys = ("sigma", "seed", "k") if spec.controller == "asm" else ("omega_rad_s",)
        items.update({k: p[k] for k in keys})
        if spec.controller == "asm":
            items["attractors_rad_s"] = ";".join(f"{a:g}" for a in p["attractors_rad_s"])
    return ",".join(f"{k}={v}" for k, v in items.items())


class TrialGraph:
    """Start, watch and stop the graph of one trial."""

    def __init__(self, spec: TrialSpec, domain_id: int | None = None):
        self.spec = spec
        spec.run_dir.mkdir(parents=True, exist_ok=True)
        overrides = {role: dict(v) for role, v in spec.overrides.items()}
        self.roles = (["recorder"] if spec.record else []) + (
            [spec.controller] if spec.controller != "none" else []
        )
        if spec.record:
            rec = overrides.setdefault("recorder", {})
            rec["bag_path"] = str(spec.run_dir)
            rec.setdefault("custom_data", trial_custom_data(spec, overrides))
            sim = overrides.setdefault("sim", {})
            # The simulator starts once the recorder subscribes to every topic in the graph.
            waits = [w for w in sim.get("wait_for_subscriptions", "").split(",") if w]
            wanted = TopicFilter.from_params(node_params("recorder", rec))
            if wanted.takes_everything:
                waits.append(f"{RECORDER_NODE}@*")
            else:  # only the graph's topics the recorder will take
                waits += [f"{RECORDER_NODE}@{t}" for t in topics.GRAPH_TOPICS if wanted(t)]
            sim["wait_for_subscriptions"] = ",".join(waits)
        self.roles.append("sim")
        # Validate everything before any process starts: a bad value is one clear line.
        load_robot_params(node_params("sim", overrides.get("sim"))["model_file"] or None)
        self.param_files = {r: write_params(r, spec.run_dir, overrides.get(r)) for r in self.roles}
        self.graph = Graph(spec.run_dir / "logs", domain_id=domain_id)

    @property
    def domain_id(self) -> int:
        return self.graph.domain_id

    def start(self) -> None:
        """Recorder first, then the controller, the simulator (the clock) last."""
        for role in self.roles:
            self._start(role, use_sim_time=role != "sim")

    def _start(self, role: str, use_sim_time: bool) -> None:
        module = REPO_CONFIG[role][0]
        args = [
            "--ros-args",
            "--params-file",
            str(self.param_files[role]),
            "-p",
            f"use_sim_time:={'true' if use_sim_time else 'false'}",
        ]
        self.graph.start_module(role, module, args)

    def wait(self, poll: Callable[[], None] | None = None, poll_s: float = 0.2) -> str:
        """Until the simulator ends or a node fails: 'finished' or 'failed:<node>'."""
        sim = next(n for n in self.graph.nodes if n.name == "sim")
        while True:
            failed = self.graph.failed()
            if failed:
                return "failed:" + failed[0].name
            others_exited = [n for n in self.graph.exited() if n.name != "sim"]
            if sim.returncode() == 0:
                return "finished"
            if others_exited:
                return "failed:" + others_exited[0].name
            if poll:
                poll()
            time.sleep(poll_s)

    def stop(self) -> dict[str, int]:
        """Simulator first, recorder last, so that it records everything sent."""
        return self.graph.stop(
            order=["sim", *[r for r in self.roles if r != "recorder"]],
            timeouts={"recorder": RECORDER_STOP_S},
        )


def check_jobs(jobs) -> None:
    """Validate every job's parameters before anything starts (ParameterError)."""
    for job in jobs:
        for role, values in job.overrides.items():
            if role in REPO_CONFIG and (values or role in ("sim", job.controller)):
                node_params(role, values)
