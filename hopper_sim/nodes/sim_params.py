"""Parameter specifications of the simulator node (values: config/sim_node.yaml)."""

from __future__ import annotations

from typing import TYPE_CHECKING

from hopper_sim.body.native_step import PhysicsStep
from hopper_sim.common.contract import Mode
from hopper_sim.common.param_spec import Spec, role_params, values

if TYPE_CHECKING:
    from hopper_sim.body.simulator import SimConfig

SIM_SPECS = [
    Spec("model_file", str),
    Spec("goal_x_m", float, -1e3, 1e3, unit="m"),
    Spec("goal_y_m", float, -1e3, 1e3, unit="m"),
    Spec("duration_s", float, 0.05, 1e6, unit="s"),
    Spec("control_dt_s", float, 1e-3, 10.0, unit="s"),
    Spec("physics_dt_s", float, 1e-5, 2e-3, unit="s"),
    Spec("physics_step", str, choices=values(PhysicsStep)),
    Spec("tip_rate_hz", float, 1.0, 10000.0, unit="Hz"),
    Spec("state_rate_hz", float, 0.0, 10000.0, unit="Hz"),
    Spec("marker_rate_hz", float, 0.0, 1000.0, unit="Hz"),
    Spec("gravity_ramp_s", float, 0.0, 60.0, unit="s"),
    Spec("settle_s", float, 0.0, 60.0, unit="s"),
    Spec("mode", str, choices=values(Mode)),
    Spec("real_time_factor", float, 0.01, 100.0),
    Spec("omega_min_rad_s", float, -1000.0, 1000.0, unit="rad/s"),
    Spec("omega_max_rad_s", float, 0.0, 1000.0, unit="rad/s"),
    Spec("command_timeout_s", float, 0.01, 60.0, unit="s"),
    # Only this controller's commands apply (RotorCommand.controller); "": the first
    # controller whose command is accepted is pinned for the rest of the trial.
    Spec("controller_node", str),
    # The simulator starts only once node wait_for_nodes[i] subscribes to wait_for_topics[i]
    # ("*": every topic published in the graph), so nothing is missed.
    Spec("wait_for_nodes", list, length=(0, 64), item=str),
    Spec("wait_for_topics", list, length=(0, 64), item=str),
    Spec("startup_timeout_s", float, 0.1, 3600.0, unit="s"),
    # Where the node writes its timing report at the end (YAML); "" = none.
    Spec("timing_file", str),
    Spec("recorder_max_lag_s", float, 0.0, 3600.0, unit="s"),
]


def sim_params(**overrides) -> dict:
    """The sim node's validated parameters: config/sim_node.yaml with ``overrides``."""
    return role_params("sim", SIM_SPECS, overrides)


def sim_config(**overrides) -> SimConfig:
    """A ``SimConfig`` from config/sim_node.yaml with ``overrides`` (parameter names)."""
    from hopper_sim.body.simulator import SimConfig  # pybullet: only when a trial is built

    return SimConfig.from_params(sim_params(**overrides))
