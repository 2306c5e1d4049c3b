"""The graph's contract in one place (no rclpy): topic names, node names and their
roles, the trial phases of ``TrialStatus.msg`` and the outcome of a trial's graph. Every
module that names a topic, a node or a phase takes it from here; the QoS of each topic is
in ``hopper_sim.ros.qos``. See docs/contract.md.
"""

from __future__ import annotations

import enum
import signal
from dataclasses import dataclass
from pathlib import Path

CLOCK = "/clock"
POSE = "/hopper/pose"  # J (beam-foot point), foot heading
TIP_STATE = "/hopper/tip_state"  # at tip_rate_hz
ROTOR_STATE = "/hopper/rotor_state"  # once per control period
GOAL_DISTANCE = "/hopper/goal_distance"  # once per control period
TRIAL_STATUS = "/hopper/trial_status"  # once per control period
ROTOR_COMMAND = "/hopper/rotor_command"  # controller -> sim
ASM_STATE = "/hopper/asm_state"  # once per control step
TRIAL_METRICS = "/hopper/trial_metrics"  # by the recorder
MARKERS = "/hopper/markers"  # ~25 Hz sim time
ROBOT_DESCRIPTION = "/robot_description"  # the URDF, transient local
JOINT_STATES = "/joint_states"  # at state_rate_hz (sim time)
TF = "/tf"  # world -> foot and every movable joint, at state_rate_hz
TF_STATIC = "/tf_static"  # the fixed joint, once, transient local
# The world-fixed frame (REP 105; z up, REP 103) every stamped message of the graph is in,
# and the root of the frame tree (/tf: world -> foot).
WORLD_FRAME = "world"
GRAPH_TOPICS = (
    CLOCK,
    POSE,
    TIP_STATE,
    ROTOR_STATE,
    GOAL_DISTANCE,
    TRIAL_STATUS,
    ROTOR_COMMAND,
    ASM_STATE,
    TRIAL_METRICS,
    MARKERS,
    ROBOT_DESCRIPTION,
    JOINT_STATES,
    TF,
    TF_STATIC,
)
TOPIC_TYPES = {  # each graph topic's message type (pkg/msg/Type): the one place for it
    CLOCK: "rosgraph_msgs/msg/Clock",
    POSE: "geometry_msgs/msg/PoseStamped",
    TIP_STATE: "hopper_interfaces_msgs/msg/TipState",
    ROTOR_STATE: "hopper_interfaces_msgs/msg/RotorState",
    GOAL_DISTANCE: "hopper_interfaces_msgs/msg/GoalDistance",
    TRIAL_STATUS: "hopper_interfaces_msgs/msg/TrialStatus",
    ROTOR_COMMAND: "hopper_interfaces_msgs/msg/RotorCommand",
    ASM_STATE: "hopper_interfaces_msgs/msg/AsmState",
    TRIAL_METRICS: "hopper_interfaces_msgs/msg/TrialMetrics",
    MARKERS: "visualization_msgs/msg/MarkerArray",
    ROBOT_DESCRIPTION: "std_msgs/msg/String",
    JOINT_STATES: "sensor_msgs/msg/JointState",
    TF: "tf2_msgs/msg/TFMessage",
    TF_STATIC: "tf2_msgs/msg/TFMessage",
}


def expected_counts(
    duration_s: float,
    control_dt_s: float,
    tip_rate_hz: float,
    marker_rate_hz: float,
    state_rate_hz: float = 0.0,
) -> dict[str, int]:
    """What the lockstep simulator and its controller publish in a trial that runs its
    whole duration (docs/contract.md): readings at t_0 .. t_N (N = duration /
    control period) with their clock, pose and rotor state; a command answering each; the
    tip samples of the N periods, every (tip_rate / marker_rate)-th a marker array, every
    (tip_rate / state_rate)-th the joint states and frames, and the static frames once.
    A bag short of these lost messages (``python -m hopper_sim.recording.bag check``)."""
    steps = round(duration_s / control_dt_s)
    tips = steps * round(tip_rate_hz * control_dt_s)
    out = dict.fromkeys((CLOCK, GOAL_DISTANCE, POSE, ROTOR_STATE, ROTOR_COMMAND), steps + 1)
    out[TIP_STATE] = tips
    if marker_rate_hz > 0:
        out[MARKERS] = tips // max(1, round(tip_rate_hz / marker_rate_hz))
    if state_rate_hz > 0:
        out[JOINT_STATES] = out[TF] = tips // max(1, round(tip_rate_hz / state_rate_hz))
        out[TF_STATIC] = 1
    return out


# Topics every ROS 2 node has; never part of the graph's own traffic or its bag.
ROS_OWN_TOPICS = frozenset({"/rosout", "/parameter_events"})


class Phase(enum.IntEnum):
    """Phase of a trial: the ``PHASE_*`` constants of ``TrialStatus.msg``."""

    RUNNING = 0
    UNSTABLE = 1  # a body part other than the foot touched the ground; trial over
    FINISHED = 2  # the configured duration elapsed; trial over
    FAILED = 3  # the simulator could not go on; trial over
    COMMAND_TIMEOUT = 4  # real-time mode: no fresh command, rotor stopped
    WAITING = 5  # lockstep mode: waiting for the command of the current step


TERMINAL_PHASES = frozenset({Phase.UNSTABLE, Phase.FINISHED, Phase.FAILED})


class Mode(enum.Enum):
    """How the simulator keeps time (sim_node.yaml ``mode``; the rules: body/command_rules.py):
    waiting for each reading's command, or against the wall clock."""

    LOCKSTEP = "lockstep"
    REALTIME = "realtime"


# ---------------------------------------------------------------- nodes and their roles
_ROOT = Path(__file__).resolve().parents[2]
REPO_ROOT = _ROOT  # the checkout: bags/ and results/ live here
SIM_NODE = "hopper_sim"
ASM_NODE = "hopper_asm"
CONSTANT_NODE = "hopper_constant"
RECORDER_NODE = "hopper_recorder"
MONITOR_NODE = "hopper_monitor"
FOXGLOVE_NODE = "hopper_foxglove"
REPLAY_NODE = "hopper_replay"  # hopper-replay's node: its ~/resume service


@dataclass(frozen=True)
class NodeRole:
    """One node of the graph: its role, the module run as ``python -m`` and its node
    class in it, the ROS node name, its parameter file (the one source of its defaults),
    the topics it publishes and the values it shares with the simulator: (its parameter,
    the simulator's) pairs, stated in the simulator's file alone and given to the node
    with the simulator's overrides (``param_spec.role_params``, ``trial_runner``)."""

    role: str
    module: str
    node_class: str
    node_name: str
    params_file: Path
    publishes: tuple[str, ...] = ()
    from_sim: tuple[tuple[str, str], ...] = ()


# The ASM's control period (the first step's; later ones from the stamps) and the limits
# it clips its commands to are the simulator's: one value each, in sim_node.yaml.
ASM_FROM_SIM = (("control_dt_s", "control_dt_s"), ("command_min_rad_s", "omega_min_rad_s"),
                ("command_max_rad_s", "omega_max_rad_s"))  # fmt: skip
SIM_TOPICS = (CLOCK, POSE, TIP_STATE, ROTOR_STATE, GOAL_DISTANCE, TRIAL_STATUS, MARKERS,
              ROBOT_DESCRIPTION, JOINT_STATES, TF, TF_STATIC)  # fmt: skip
ROLES = {
    r.role: r
    for r in (
        NodeRole("sim", "hopper_sim.nodes.sim_node", "SimNode", SIM_NODE,
                 _ROOT / "hopper_sim" / "config" / "sim_node.yaml", SIM_TOPICS),
        NodeRole("asm", "hopper_asm.asm_node", "AsmNode", ASM_NODE,
                 _ROOT / "hopper_asm" / "config" / "asm_node.yaml", (ROTOR_COMMAND, ASM_STATE),
                 ASM_FROM_SIM),
        NodeRole("constant", "hopper_asm.constant_node", "ConstantNode", CONSTANT_NODE,
                 _ROOT / "hopper_asm" / "config" / "constant_node.yaml", (ROTOR_COMMAND,)),
        NodeRole("recorder", "hopper_sim.nodes.recorder_node", "RecorderNode", RECORDER_NODE,
                 _ROOT / "hopper_sim" / "config" / "recorder_node.yaml", (TRIAL_METRICS,)),
        NodeRole("foxglove", "hopper_sim.nodes.foxglove_bridge", "FoxgloveBridge", FOXGLOVE_NODE,
                 _ROOT / "hopper_sim" / "config" / "foxglove_bridge.yaml"),
    )
}  # fmt: skip
CONTROLLER_ROLES = ("asm", "constant")
# A trial's nodes in one process (hopper_sim.launch.composed): the roles it can hold and
# the name of its process in a graph.
COMPOSABLE_ROLES = ("sim", *CONTROLLER_ROLES, "recorder")
COMPOSED_MODULE = "hopper_sim.launch.composed"
COMPOSED_PROCESS = "composed"


class Composition(enum.Enum):
    """How a trial's nodes run: one process each (the graph a user watches and swaps
    nodes of), or composed into one process with intra-process delivery (campaigns)."""

    PROCESSES = "processes"
    COMPOSED = "composed"


class ExitCode(enum.IntEnum):
    """The exit codes of every process and command line of the project."""

    OK = 0
    FAILURE = 1  # the run went wrong: a node failed, a bag incomplete, messages lost or extra
    USAGE = 2  # bad input (argument, parameter, file): one line on stderr, nothing written
    GRAPH_INCOMPLETE = 3  # what it needs is not there: a node's graph at start, no subscriber
    TRIAL_FAILED = 4  # the simulator could not go on (PHASE_FAILED)
    WRITE_FAILED = 5  # the recorder could not write the bag
    INTERRUPTED = 130  # stopped by Ctrl-C / SIGTERM before its work was done (128 + SIGINT)


# The signals that stop every process and command line of the project (Ctrl-C, SIGTERM).
STOP_SIGNALS = (signal.SIGINT, signal.SIGTERM)

# Environment variable naming a node's end of its graph's parent-liveness pipe.
PARENT_FD_ENV = "HOPPER_PARENT_FD"


class Status(enum.Enum):
    """How a trial's graph ended."""

    FINISHED = "finished"  # the simulator ended the trial (its duration or an instability)
    FAILED = "failed"  # a node exited on its own before the simulator was done
    INTERRUPTED = "interrupted"  # stopped from outside (Ctrl-C, SIGTERM, a campaign stop)


@dataclass(frozen=True)
class Outcome:
    """The end of one trial's graph; ``node`` names the node that failed."""

    status: Status
    node: str = ""

    def __str__(self) -> str:
        return f"failed ({self.node})" if self.status is Status.FAILED else self.status.value
