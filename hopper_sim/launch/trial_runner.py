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
from hopper_sim.body.robot_params import load_robot_params
from hopper_sim.common import contract
from hopper_sim.common.contract import ROLES, Composition, Outcome, Status
from hopper_sim.common.param_spec import ParameterError, role_params
from hopper_sim.common.run_layout import LOGS_DIR, PARAMS_DIR, logs_dir, sim_timing_path
from hopper_sim.launch.graph import Discovery, DomainLease, Graph
from hopper_sim.nodes.foxglove_params import FOXGLOVE_SPECS
from hopper_sim.nodes.recorder_params import RECORDER_SPECS, TopicFilter
from hopper_sim.nodes.sim_params import SIM_SPECS

ROLE_SPECS = {
    "sim": SIM_SPECS,
    "asm": ASM_SPECS,
    "constant": CONSTANT_SPECS,
    "recorder": RECORDER_SPECS,
    "foxglove": FOXGLOVE_SPECS,
}
# The recorder drains what its subscriptions hold after SIGINT (recorder_node.DRAIN_MAX_S)
RECORDER_STOP_S = 15.0


@dataclass
class TrialSpec:
    run_dir: Path
    controller: str = "asm"  # asm | constant | none
    record: bool = True  # the bag is written into run_dir itself (run_dir/<name>_0.mcap)
    foxglove: bool = False  # a Foxglove bridge beside the graph (overrides["foxglove"])
    labels: dict[str, str] = field(default_factory=dict)  # e.g. trial index, into the bag
    overrides: dict[str, dict] = field(default_factory=dict)  # role -> {param: value}
    composition: Composition = Composition.PROCESSES  # composed: one process (launch.composed)
    prefix: tuple[str, ...] = ()  # before each node's command (Graph's prefix), e.g. valgrind
    discovery: Discovery = Discovery.LOCALHOST  # SUBNET: a controller on another machine


def node_params(role: str, overrides: dict | None = None) -> dict:
    """The validated parameters a node of ``role`` would run with."""
    return role_params(role, ROLE_SPECS[role], overrides)


def share_sim_values(overrides: dict[str, dict], roles) -> dict[str, dict]:
    """``overrides`` with, for each of ``roles`` sharing values with the simulator
    (``NodeRole.from_sim``), the simulator's values (its overrides included) where the
    role's own overrides do not set them: a ``--params`` sim control period or command
    limit reaches the controller too."""
    out = {role: dict(v) for role, v in overrides.items()}
    sharing = [r for r in dict.fromkeys(roles) if r in ROLES and ROLES[r].from_sim]
    if sharing:
        sim = node_params("sim", out.get("sim"))
        for role in sharing:
            own = out.setdefault(role, {})
            for name, sim_name in ROLES[role].from_sim:
                own.setdefault(name, sim[sim_name])
    return out


def wait_for_subscriber(sim: dict, node: str, topics: list[str]) -> None:
    """Hold the trial (the sim node's overrides ``sim``) until ``node`` subscribes to each
    of ``topics`` ("*": every topic published in the graph); a wait already asked (a
    rerun from a run's own parameter files holds them) is not asked twice."""
    nodes, wanted = list(sim.get("wait_for_nodes", [])), list(sim.get("wait_for_topics", []))
    for topic in topics:
        if (node, topic) not in zip(nodes, wanted, strict=False):
            nodes.append(node)
            wanted.append(topic)
    sim["wait_for_nodes"], sim["wait_for_topics"] = nodes, wanted


def write_params(role: str, run_dir: Path, overrides: dict | None) -> Path:
    node_name = ROLES[role].node_name
    values = node_params(role, overrides)
    path = run_dir / PARAMS_DIR / f"{node_name}.yaml"
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(
        yaml.safe_dump({node_name: {"ros__parameters": copy.deepcopy(values)}}, sort_keys=False)
    )
    return path


def trial_custom_data(spec: TrialSpec, overrides: dict[str, dict]) -> list[str]:
    """What the offline analysis needs to know of the trial, from the bag alone: the
    recorder's ``custom_data`` entries, "key=value" (values in YAML flow form)."""
    items = {"controller": spec.controller, **spec.labels}
    if spec.controller in contract.CONTROLLER_ROLES:
        p = node_params(spec.controller, overrides.get(spec.controller))
        keys = ("sigma", "seed", "k", "attractors_rad_s") if spec.controller == "asm" else ()
        items.update({k: p[k] for k in keys or ("omega_rad_s",)})
    return [f"{k}={_flow(v)}" for k, v in items.items()]


def _flow(value) -> str:
    """A value as one line of YAML (lists as [a, b]); strings as they are."""
    if isinstance(value, str):
        return value
    text = yaml.safe_dump(value, default_flow_style=True, width=10**6)
    return text.strip().removesuffix("...").strip()


def check_composable(spec: TrialSpec) -> None:
    """A composed trial holds its own nodes only (ParameterError)."""
    if spec.composition is Composition.COMPOSED and (spec.controller == "none" or spec.foxglove):
        raise ParameterError(
            "a composed trial holds its own nodes only: its controller must be "
            f"{' or '.join(contract.CONTROLLER_ROLES)}, and no Foxglove bridge"
        )


def trial_roles(spec: TrialSpec) -> list[str]:
    """The trial's nodes, in the order they start: recorder, bridge, controller, sim."""
    return (
        (["recorder"] if spec.record else [])
        + (["foxglove"] if spec.foxglove else [])
        + ([spec.controller] if spec.controller != "none" else [])
        + ["sim"]
    )


def recorder_overrides(spec: TrialSpec, overrides: dict[str, dict]) -> None:
    """Into ``overrides``: the recorder's bag and custom data, and (as processes) the
    simulator's wait for it to subscribe to every topic of the graph it records."""
    rec = overrides.setdefault("recorder", {})
    rec["bag_path"] = str(spec.run_dir)
    rec.setdefault("custom_data", trial_custom_data(spec, overrides))
    sim = overrides.setdefault("sim", {})
    # The simulator starts once the recorder subscribes to every topic in the graph.
    wanted = TopicFilter.from_params(node_params("recorder", rec))
    if wanted.takes_everything:
        topics = ["*"]
    else:  # the topics this graph's other nodes publish that the recorder takes
        publishers = [r for r in ("sim", spec.controller) if r in ROLES]
        published = [t for r in publishers for t in ROLES[r].publishes]
        if spec.controller == "none":  # an outside controller's commands
            published.append(contract.ROTOR_COMMAND)
        topics = [t for t in dict.fromkeys(published) if wanted(t)]
    if spec.composition is not Composition.COMPOSED:  # composed waits for it itself
        wait_for_subscriber(sim, contract.RECORDER_NODE, topics)


def prepare_run(spec: TrialSpec) -> dict[str, Path]:
    """Check every parameter of the trial (ParameterError: one clear line, before
    anything is written), then write each node's parameter file into the run
    directory: role -> its file, in the order the nodes start."""
    check_composable(spec)
    overrides = share_sim_values(spec.overrides, [spec.controller])
    roles = trial_roles(spec)
    if spec.record:
        recorder_overrides(spec, overrides)
    sim = overrides.setdefault("sim", {})
    if spec.foxglove:  # the live view shows the trial from its start
        wait_for_subscriber(sim, contract.FOXGLOVE_NODE, [contract.TF])
    # The run's own files are this run's, also when its parameters are another run's.
    sim["timing_file"] = str(sim_timing_path(spec.run_dir))
    if spec.controller in contract.CONTROLLER_ROLES:  # nobody else drives this robot
        sim.setdefault("controller_node", ROLES[spec.controller].node_name)
    checked = {role: node_params(role, overrides.get(role)) for role in roles}
    sim_p = checked["sim"]
    load_robot_params(sim_p["model_file"] or None)
    if spec.controller in contract.CONTROLLER_ROLES:
        check_command_range(spec.controller, overrides.get(spec.controller), sim_p)
    if holds_run(spec.run_dir):
        raise ParameterError(f"{spec.run_dir} already holds a run: choose another --bag")
    spec.run_dir.mkdir(parents=True, exist_ok=True)
    return {r: write_params(r, spec.run_dir, overrides.get(r)) for r in roles}


def composed_args(param_files: dict[str, Path]) -> list[str]:
    """The composed process's arguments for these nodes' parameter files
    (``launch.composed``): the simulator is the clock, the others follow /clock."""
    roles = list(param_files)
    args = ["--nodes", ",".join(roles), "--ros-args"]
    for role in roles:
        args += ["--params-file", str(param_files[role])]
    for role in roles:
        if role != "sim":
            args += ["-p", f"{ROLES[role].node_name}:use_sim_time:=true"]
    return args


class TrialGraph:
    """Start, watch and stop the graph of one trial."""

    def __init__(self, spec: TrialSpec, domain_id: int | None = None):
        self.spec = spec
        self.composed = spec.composition is Composition.COMPOSED
        lease = DomainLease(domain_id)  # a domain taken is refused before anything is written
        try:
            self.param_files = prepare_run(spec)
        except BaseException:
            lease.release()
            raise
        self.roles = list(self.param_files)
        self.graph = Graph(
            logs_dir(spec.run_dir), prefix=spec.prefix, discovery=spec.discovery, lease=lease
        )

    @property
    def domain_id(self) -> int:
        return self.graph.domain_id

    @property
    def clock_process(self) -> str:
        """The process whose exit ends the trial: the simulator's."""
        return contract.COMPOSED_PROCESS if self.composed else "sim"

    def start(self) -> None:
        """Recorder first, then the controller, the simulator (the clock) last; or the
        composed process holding them all."""
        if self.composed:
            self._start_composed()
            return
        for role in self.roles:
            self._start(role, use_sim_time=role != "sim")

    def _start_composed(self) -> None:
        args = composed_args(self.param_files)
        self.graph.start_module(contract.COMPOSED_PROCESS, contract.COMPOSED_MODULE, args)

    def _start(self, role: str, use_sim_time: bool) -> None:
        module = ROLES[role].module
        args = [
            "--ros-args",
            "--params-file",
            str(self.param_files[role]),
            "-p",
            f"use_sim_time:={'true' if use_sim_time else 'false'}",
        ]
        self.graph.start_module(role, module, args)

    def wait(self, poll: Callable[[], None] | None = None, poll_s: float = 0.2) -> Outcome:
        """Until the simulator ends (finished) or another node exits (failed)."""
        sim = next(n for n in self.graph.nodes if n.name == self.clock_process)
        while True:
            failed = self.graph.failed()
            if failed:
                return Outcome(Status.FAILED, failed[0].name)
            others_exited = [n for n in self.graph.exited() if n is not sim]
            if sim.returncode() == contract.ExitCode.OK:
                return Outcome(Status.FINISHED)
            if others_exited:
                return Outcome(Status.FAILED, others_exited[0].name)
            if poll:
                poll()
            time.sleep(poll_s)

    def stop(self) -> dict[str, int]:
        """Simulator first, recorder last, so that it records everything sent."""
        return self.graph.stop(
            order=["sim", *[r for r in self.roles if r != "recorder"]],
            timeouts={"recorder": RECORDER_STOP_S, contract.COMPOSED_PROCESS: RECORDER_STOP_S},
        )


def holds_run(run_dir: Path) -> bool:
    """A run directory already used: a bag, its metadata or a node's parameter files."""
    return (
        run_dir.is_dir()
        and any((run_dir / n).exists() for n in ("metadata.yaml", PARAMS_DIR, LOGS_DIR))
        or any(run_dir.glob("*.mcap"))
    )


def check_command_range(controller: str, overrides: dict | None, sim: dict) -> None:
    """What the controller can send must lie within what the simulator accepts, or a
    lockstep trial would wait for ever on rejected commands (ParameterError)."""
    p = node_params(controller, overrides)
    lo, hi = sim["omega_min_rad_s"], sim["omega_max_rad_s"]
    if controller == "constant":
        out, what = not lo <= p["omega_rad_s"] <= hi, f"omega_rad_s = {p['omega_rad_s']:g}"
    else:
        cmin, cmax = p["command_min_rad_s"], p["command_max_rad_s"]
        out, what = cmin < lo or cmax > hi, f"commands [{cmin:g}, {cmax:g}]"
    if out:
        raise ParameterError(
            f"{controller}: {what} rad/s outside what the simulator accepts, "
            f"[{lo:g}, {hi:g}] rad/s (sim omega_min_rad_s / omega_max_rad_s)"
        )


def check_jobs(jobs) -> None:
    """Validate every job's parameters before anything starts (ParameterError)."""
    for job in jobs:
        for role, values in job.overrides.items():
            if role in ROLE_SPECS and (values or role in ("sim", job.controller)):
                node_params(role, values)
        if job.controller in contract.CONTROLLER_ROLES:
            overrides = share_sim_values(job.overrides, [job.controller])
            sim = node_params("sim", overrides.get("sim"))
            check_command_range(job.controller, overrides.get(job.controller), sim)
