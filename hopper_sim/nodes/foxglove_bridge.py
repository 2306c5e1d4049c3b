"""Foxglove bridge node: every topic of the graph, live, in the Foxglove app
(``ws://localhost:8765``), relayed as raw CDR through ``viewing.foxglove_relay``.

Every topic is taken best effort (a viewer never holds the trial back) except the latched
ones (``/robot_description``, ``/tf_static``: transient local, depth 1), taken reliable and
transient local and kept by the relay for viewers that connect later.
``run_demo.py --foxglove [PORT]`` starts it beside the graph; it also relays a replay.
"""

from __future__ import annotations

import sys
from pathlib import Path

from rclpy.clock import Clock as RosClock
from rclpy.clock import ClockType
from rclpy.node import Node
from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy
from rclpy.serialization import deserialize_message
from rosgraph_msgs.msg import Clock

from hopper_sim.common import contract
from hopper_sim.common.ros_time import stamp_ns
from hopper_sim.nodes.foxglove_params import FOXGLOVE_SPECS
from hopper_sim.recording.ros_types import message_class, new_topics, qos_from_dicts
from hopper_sim.ros.node_main import run_node, spin
from hopper_sim.ros.node_params import fail_parameter, node_parameters
from hopper_sim.viewing.foxglove_relay import FoxgloveRelay, RelayError

VIEW_DEPTH = 100  # samples a stream subscription holds for the relay
STREAM_VIEW = QoSProfile(  # never holds the graph back: a viewer may fall behind
    depth=VIEW_DEPTH, history=HistoryPolicy.KEEP_LAST, reliability=ReliabilityPolicy.BEST_EFFORT
)
RESEND_PERIOD_S = 0.1  # a new viewer gets the URDF and static frames within this


class FoxgloveBridge(Node):
    def __init__(self):
        super().__init__(contract.FOXGLOVE_NODE)
        self.log = self.get_logger()
        p = self.p = node_parameters(self, FOXGLOVE_SPECS)
        try:
            self.relay = FoxgloveRelay(p["host"], p["port"], contract.TOPIC_TYPES)
        except RelayError as e:
            fail_parameter(self, f"parameters 'host'/'port': {e}")
        if not self.relay.local_only:
            self.log.warning(
                f"serving on {p['host']}:{self.relay.port}: anyone who reaches this address "
                "sees the whole graph (no authentication)"
            )
        if p["port_file"]:
            Path(p["port_file"]).write_text(f"{self.relay.port}\n")
        self.log.info(f"Foxglove: open ws://{p['host']}:{self.relay.port}")
        self.sim_ns = 0
        self.subs: dict[str, object] = {}
        wall = RosClock(clock_type=ClockType.STEADY_TIME)
        self.create_timer(p["discovery_period_s"], self.discover, clock=wall)
        self.create_timer(RESEND_PERIOD_S, self.relay.resend_latched, clock=wall)
        self.discover()

    def _wanted(self, topic: str) -> bool:
        if topic in contract.ROS_OWN_TOPICS:
            return False
        return self.p["relay_all"] or topic in contract.GRAPH_TOPICS

    def discover(self) -> None:
        for topic, type_name, offered, _ in new_topics(self, self.subs, self._wanted):
            # latched: every publisher keeps its one last message for late joiners
            latched = all(o["durability"] == "transient_local" and o["depth"] <= 1 for o in offered)
            q = qos_from_dicts(offered, depth=1) if latched else STREAM_VIEW
            try:
                cls = message_class(type_name)
                self.relay.add_topic(topic, type_name, latched)
            except (LookupError, ImportError, AttributeError) as e:
                self.log.warning(f"not relaying {topic} ({type_name}): {e}")
                self.subs[topic] = None
                continue
            self.subs[topic] = self.create_subscription(
                cls, topic, lambda data, t=topic: self.on_message(t, data), q, raw=True
            )
            kind = "latched" if latched else "stream"
            self.log.info(f"relaying {topic} [{type_name}] ({kind}, offered {offered})")

    def on_message(self, topic: str, data: bytes) -> None:
        if topic == contract.CLOCK:
            self.sim_ns = stamp_ns(deserialize_message(data, Clock).clock)
            self.relay.broadcast_time(self.sim_ns)
        self.relay.relay(topic, data, self.sim_ns)

    def run(self) -> int:
        spin(self)
        return contract.ExitCode.OK

    def close(self) -> None:
        if not self.relay.close():  # on stderr: after a signal, rclpy's logger has no /rosout
            print(
                f"[WARN] [{contract.FOXGLOVE_NODE}]: a viewer stopped reading: the server "
                "ends without waiting for it",
                file=sys.stderr,
                flush=True,
            )
        self.destroy_node()


def main() -> int:
    return run_node(
        contract.FOXGLOVE_NODE, FoxgloveBridge, FoxgloveBridge.run, FoxgloveBridge.close
    )


def standalone(argv=None) -> int:
    """``hopper-foxglove [--port P] [--host H]``: the bridge on its own (beside a replay or
    a graph started elsewhere, on this shell's ROS_DOMAIN_ID), with its package YAML."""
    from hopper_sim.common.cli import OneLineParser, int_in, yaml_default

    ap = OneLineParser(prog="hopper-foxglove", description=standalone.__doc__)
    ap.add_argument(
        "--port", type=int_in(0, 65535), help=f"default: {yaml_default('foxglove', 'port')}"
    )
    ap.add_argument("--host", help=f"default: {yaml_default('foxglove', 'host')}")
    ap.add_argument("--relay-all", action="store_true", help="every topic, not only the graph's")
    args = ap.parse_args(argv)
    ros = ["--ros-args", "--params-file", str(contract.ROLES["foxglove"].params_file)]
    for name, value in (("port", args.port), ("host", args.host)):
        if value is not None:
            ros += ["-p", f"{name}:={value}"]
    if args.relay_all:
        ros += ["-p", "relay_all:=true"]
    sys.argv = [sys.argv[0], *ros]
    return main()


if __name__ == "__main__":
    sys.exit(main())
