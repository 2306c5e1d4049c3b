"""Each fact of the graph's contract stated once: the copies that cannot be derived
(a message's constants) are tied to their source by a test."""

from __future__ import annotations

from hopper_interfaces_msgs.msg import TrialStatus
from hopper_sim.common import contract
from hopper_sim.common.contract import ExitCode, Phase


def test_phase_is_trial_status_phase_constants():
    """``Phase`` repeats ``TrialStatus.msg``'s ``PHASE_*`` (the contract imports no
    message module): the same names and the same values, none missing on either side."""
    msg = {n[len("PHASE_") :]: getattr(TrialStatus, n) for n in dir(TrialStatus)
           if n.startswith("PHASE_")}  # fmt: skip
    assert msg, "TrialStatus has no PHASE_* constants"
    assert {p.name: p.value for p in Phase} == msg


def test_every_role_names_its_node_class():
    """The one role table gives each role's module and class: what the composed process
    builds (``node_classes``) and what ``python -m <module>`` runs are the same class."""
    import importlib

    from hopper_sim.launch.composed_trial import node_classes

    for r in contract.ROLES.values():
        cls = getattr(importlib.import_module(r.module), r.node_class)
        assert isinstance(cls, type) and cls.__module__ == r.module, r.role
    classes = node_classes()
    assert set(classes) == set(contract.COMPOSABLE_ROLES)
    assert all(c.__name__ == contract.ROLES[r].node_class for r, c in classes.items())


def test_override_files_name_the_roles_of_the_contract():
    from hopper_sim.launch.overrides import ROLES, lean_overrides

    assert ROLES == tuple(contract.ROLES)
    assert set(lean_overrides()) == set(contract.ROLES)


def test_option_parameters_allow_what_their_enum_decides_on():
    """Each option a parameter file chooses is an enum the code decides on: the spec
    allows exactly its values, and the file's value is one of them."""
    from hopper_asm.activity import Activity
    from hopper_asm.asm import Initial, NoiseModel
    from hopper_asm.asm_params import ASM_SPECS
    from hopper_sim.body.native_step import PhysicsStep
    from hopper_sim.common.contract import Mode
    from hopper_sim.launch.trial_runner import node_params
    from hopper_sim.nodes.recorder_params import RECORDER_SPECS
    from hopper_sim.nodes.sim_params import SIM_SPECS
    from hopper_sim.recording.bag_writer import Compression

    options = [
        ("sim", SIM_SPECS, "mode", Mode),
        ("sim", SIM_SPECS, "physics_step", PhysicsStep),
        ("asm", ASM_SPECS, "initial", Initial),
        ("asm", ASM_SPECS, "noise_model", NoiseModel),
        ("asm", ASM_SPECS, "activity", Activity),
        ("recorder", RECORDER_SPECS, "compression", Compression),
    ]
    for role, specs, name, kind in options:
        spec = next(s for s in specs if s.name == name)
        assert spec.choices == tuple(k.value for k in kind), name
        assert kind(node_params(role)[name]) in kind
    assert {s.name for specs in (SIM_SPECS, ASM_SPECS, RECORDER_SPECS) for s in specs
            if s.choices} == {name for _, _, name, _ in options}  # fmt: skip


def test_exit_codes_are_the_contract_s():
    """One table of exit codes: what the command lines and the nodes return is it (the
    simulator's and the recorder's own constants included)."""
    from hopper_sim.common.cli import OneLineParser
    from hopper_sim.nodes import recorder_node, sim_node
    from hopper_sim.recording.bag import main as bag_main

    assert sim_node.EXIT_TRIAL_FAILED == ExitCode.TRIAL_FAILED
    assert recorder_node.EXIT_WRITE_FAILED == ExitCode.WRITE_FAILED
    assert bag_main(["info", "/nonexistent/bag"]) is ExitCode.USAGE
    try:
        OneLineParser(prog="x").parse_args(["--no-such-option"])
    except SystemExit as e:
        assert e.code is ExitCode.USAGE
    else:
        raise AssertionError("a bad argument did not exit")
