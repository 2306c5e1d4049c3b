"""Each fact of the graph's contract stated once: the copies that cannot be derived
(a message's constants) are tied to their source by a test."""

from __future__ import annotations

from hopper_interfaces_msgs.msg import TrialStatus
from hopper_sim.common import contract
from hopper_sim.common.contract import Phase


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

    from hopper_sim.nodes.composed import node_classes

    for r in contract.ROLES.values():
        cls = getattr(importlib.import_module(r.module), r.node_class)
        assert isinstance(cls, type) and cls.__module__ == r.module, r.role
    classes = node_classes()
    assert set(classes) == set(contract.COMPOSABLE_ROLES)
    assert all(c.__name__ == contract.ROLES[r].node_class for r, c in classes.items())


def test_override_files_name_the_roles_of_the_contract():
    from hopper_sim.experiments.overrides import ROLES, lean_overrides

    assert ROLES == tuple(contract.ROLES)
    assert set(lean_overrides()) == set(contract.ROLES)
