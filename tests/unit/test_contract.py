"""Each fact of the graph's contract stated once: the copies that cannot be derived
(a message's constants) are tied to their source by a test."""

from __future__ import annotations

from hopper_interfaces_msgs.msg import TrialStatus
from hopper_sim.common.contract import Phase


def test_phase_is_trial_status_phase_constants():
    """``Phase`` repeats ``TrialStatus.msg``'s ``PHASE_*`` (the contract imports no
    message module): the same names and the same values, none missing on either side."""
    msg = {n[len("PHASE_") :]: getattr(TrialStatus, n) for n in dir(TrialStatus)
           if n.startswith("PHASE_")}  # fmt: skip
    assert msg, "TrialStatus has no PHASE_* constants"
    assert {p.name: p.value for p in Phase} == msg
