"""A value two nodes share is stated once: the ASM's control period and command limits
are the simulator's (sim_node.yaml), overrides of the simulator's reach the ASM, and the
ASM's own overrides still win."""

from __future__ import annotations

import yaml

from hopper_sim.common import contract
from hopper_sim.common.param_spec import load_ros_params_yaml
from hopper_sim.launch.campaign import Job
from hopper_sim.launch.trial_runner import (
    check_jobs,
    node_params,
    share_sim_values,
    write_params,
)

SHARED = dict(contract.ROLES["asm"].from_sim)  # the ASM's name -> the simulator's


def test_the_asm_file_states_none_of_the_values_it_shares_with_the_simulator():
    asm = contract.ROLES["asm"]
    assert set(SHARED) == {"control_dt_s", "command_min_rad_s", "command_max_rad_s"}
    assert not set(SHARED) & set(load_ros_params_yaml(asm.params_file, asm.node_name))
    sim, p = node_params("sim"), node_params("asm")
    assert {name: p[name] for name in SHARED} == {n: sim[s] for n, s in SHARED.items()}


def test_a_simulator_override_reaches_the_asm_file_and_its_own_wins(tmp_path):
    sim = {"control_dt_s": 0.1, "omega_min_rad_s": 5.0, "omega_max_rad_s": 50.0}
    shared = share_sim_values({"sim": sim}, ["asm", "recorder"])
    assert shared["sim"] == sim and "recorder" not in shared
    written = yaml.safe_load(write_params("asm", tmp_path, shared["asm"]).read_text())
    p = written[contract.ASM_NODE]["ros__parameters"]
    assert (p["control_dt_s"], p["command_min_rad_s"], p["command_max_rad_s"]) == (0.1, 5.0, 50.0)
    own = share_sim_values({"sim": sim, "asm": {"command_max_rad_s": 40.0}}, ["asm"])
    assert own["asm"]["command_max_rad_s"] == 40.0 and own["asm"]["control_dt_s"] == 0.1
    assert share_sim_values({}, ["constant"]) == {}


def test_a_lower_simulator_limit_is_not_refused_for_the_asm_it_now_limits():
    """Before, the ASM kept its own 100 rad/s limit and a --params sim omega_max_rad_s of
    50 was refused as outside what the simulator accepts."""
    check_jobs([Job("low", "asm", {"sim": {"omega_max_rad_s": 50.0}})])


def test_the_config_dataclasses_take_every_value_from_their_file():
    """No dataclass default beside the YAML (the simulator's marker rate defaulted to 0
    where sim_node.yaml says 25): every field has none, and each is the file's."""
    import dataclasses

    from hopper_asm.asm import AsmConfig
    from hopper_asm.asm_params import asm_config
    from hopper_sim.body.simulator import SimConfig
    from hopper_sim.nodes.sim_params import sim_config

    for cls in (SimConfig, AsmConfig):
        defaulted = [f.name for f in dataclasses.fields(cls)
                     if f.default is not dataclasses.MISSING
                     or f.default_factory is not dataclasses.MISSING]  # fmt: skip
        assert not defaulted, (cls.__name__, defaulted)
    sim, cfg = node_params("sim"), sim_config()
    assert cfg.marker_rate_hz == sim["marker_rate_hz"] == 25.0
    assert cfg.physics_step.value == sim["physics_step"]
    assert asm_config().dt_s == sim["control_dt_s"]
