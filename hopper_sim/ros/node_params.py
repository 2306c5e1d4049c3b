"""Declare a node's parameters from its specs, and validate them (the node's YAML file
gives the values).

Every parameter is declared with a ``ParameterDescriptor`` built from its ``Spec``
(description with unit and allowed values, numeric range, read-only), so ``ros2 param
describe`` and any other ROS tool see what is allowed. None of them can change while a
node runs, so all are read-only: a ``set_parameters`` call is refused with that reason
instead of reading back a value the node ignores. ROS's own parameters that a trial
depends on (``FIXED_ROS_OWN``: ``use_sim_time``) are declared by rclpy itself, writable;
``node_parameters`` refuses a change of them too, with the reason, once the node's own are
declared (one callback per node, so composed nodes and processes alike). A bad, missing or
unknown parameter ends the node at start: one FATAL log line naming it and its allowed
range, exit code 2.
"""

from __future__ import annotations

import sys

from rcl_interfaces.msg import (
    FloatingPointRange,
    IntegerRange,
    ParameterDescriptor,
    SetParametersResult,
)

from hopper_sim.common.contract import ExitCode
from hopper_sim.common.param_spec import ParameterError, Spec, validate

_ROS_OWN = {"use_sim_time", "start_type_description_service"}
# ROS's own parameters rclpy declares writable that a running trial depends on: switching
# the recorder's use_sim_time to false mid-trial moved its log times to the wall clock
# (a 250 s trial's bag then spanned 1.8e9 s, and its replay waited as long between two
# messages). start_type_description_service is declared read-only by rclpy already.
FIXED_ROS_OWN = ("use_sim_time",)


class ParameterExit(SystemExit):
    pass


def fail_parameter(node, message: str):
    """End the node at start: a FATAL log line, the same line on stderr, exit code 2."""
    node.get_logger().fatal(message)
    print(f"{node.get_name()}: {message}", file=sys.stderr, flush=True)
    raise ParameterExit(ExitCode.USAGE)


def descriptor(spec: Spec) -> ParameterDescriptor:
    """What ROS tools show of ``spec``: description, range, read-only."""
    text = f"{spec.help}; must be {spec.allowed()}" if spec.help else f"must be {spec.allowed()}"
    d = ParameterDescriptor(description=text, read_only=True, dynamic_typing=True)
    if spec.kind is float and spec.lo is not None and spec.hi is not None:
        d.floating_point_range = [FloatingPointRange(from_value=spec.lo, to_value=spec.hi)]
    elif spec.kind is int and spec.lo is not None and spec.hi is not None:
        d.integer_range = [IntegerRange(from_value=int(spec.lo), to_value=int(spec.hi), step=1)]
    if spec.choices:
        d.additional_constraints = "one of: " + ", ".join(spec.choices)
    return d


def node_parameters(node, specs: list[Spec]) -> dict:
    """Validate the values given to ``node`` (its parameter file) against ``specs`` and
    declare each with its descriptor; returns the validated values."""
    # The overrides are what the node was started with (its --params-file); rclpy keeps
    # them on the node until a parameter of that name is declared.
    raw = {}
    for name, param in node._parameter_overrides.items():
        if name in _ROS_OWN:
            continue
        value = param.value
        if hasattr(value, "tolist"):  # array.array / numpy arrays of numbers
            value = value.tolist()
        raw[name] = value
    try:
        values = validate(raw, specs, node.get_name())
    except ParameterError as e:
        fail_parameter(node, str(e))
    for spec in specs:
        value = values[spec.name]
        # rclpy cannot type an empty list: declare it unset (the spec reads that as [])
        node.declare_parameter(spec.name, value if value != [] else None, descriptor(spec))
    fix_ros_own(node)
    return values


def fix_ros_own(node) -> None:
    """Refuse, from now on, any change of ``FIXED_ROS_OWN`` on ``node``, saying why. rclpy
    asks the callback added last first and stops at the first refusal, so the time
    source's own callback (which would switch the clock) is never reached."""
    started = {name: node.get_parameter(name).value for name in FIXED_ROS_OWN}

    def refuse(parameters) -> SetParametersResult:
        for p in parameters:
            if p.name in started:
                return SetParametersResult(
                    successful=False,
                    reason=f"{p.name} is fixed while the node runs (started with "
                    f"{started[p.name]}): the trial's clock and its bag's log times follow it",
                )
        return SetParametersResult(successful=True)

    node.add_on_set_parameters_callback(refuse)
