"""Parameter specifications of the Foxglove bridge (values: config/foxglove_bridge.yaml)."""

from hopper_sim.common.param_spec import Spec

FOXGLOVE_SPECS = [
    Spec("host", str),
    Spec("port", int, 0, 65535),
    Spec("port_file", str),
    Spec("relay_all", bool),
    Spec("discovery_period_s", float, 0.01, 60.0, unit="s"),
]
