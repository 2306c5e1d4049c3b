"""Load a node's ROS parameters (from its YAML file) and validate them against its specs.

A bad or missing parameter ends the node at start: one FATAL log line naming the
parameter and its allowed range, and exit code 2 (``ParameterExit``).
"""

from __future__ import annotations

import sys

from hopper_sim.param_spec import ParameterError, Spec, validate

EXIT_BAD_PARAMETER = 2
_ROS_OWN = {"use_sim_time", "start_type_description_service"}


class ParameterExit(SystemExit):
    pass


def fail_parameter(node, message: str):
    """End the node at start: a FATAL log line, the same line on stderr, exit code 2."""
    node.get_logger().fatal(message)
    print(f"{node.get_name()}: {message}", file=sys.stderr, flush=True)
    raise ParameterExit(EXIT_BAD_PARAMETER)


def node_parameters(node, specs: list[Spec]) -> dict:
    """All parameters given to ``node`` (declared from overrides), validated."""
    raw = {}
    for name, param in node.get_parameters_by_prefix("").items():
        if name in _ROS_OWN:
            continue
        value = param.value
        if hasattr(value, "tolist"):  # array.array / numpy arrays of numbers
            value = value.tolist()
        raw[name] = value
    try:
        return validate(raw, specs, node.get_name())
    except ParameterError as e:
        fail_parameter(node, str(e))
