"""Synthetic bags written with the project's own writer: a trial's topics at the sim's
rates (from its node YAML), without running a simulation."""

from __future__ import annotations

from pathlib import Path

from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from rclpy.serialization import serialize_message

from hopper_sim.common import contract
from hopper_sim.launch.trial_runner import node_params
from hopper_sim.recording.bag_writer import BagWriter, TopicInfo
from hopper_sim.recording.ros_types import message_class, qos_to_dict

SIM = node_params("sim")
TIP_DT_NS = round(1e9 / SIM["tip_rate_hz"])  # the finest tick of the sim's streams
PER_PERIOD = (contract.CLOCK, contract.GOAL_DISTANCE, contract.POSE, contract.ROTOR_STATE,
              contract.ROTOR_COMMAND, contract.TRIAL_STATUS, contract.ASM_STATE)  # fmt: skip
ONCE = (contract.ROBOT_DESCRIPTION, contract.TF_STATIC)
RELIABLE = qos_to_dict(QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE))
LATCHED = qos_to_dict(
    QoSProfile(
        depth=1,
        reliability=ReliabilityPolicy.RELIABLE,
        durability=DurabilityPolicy.TRANSIENT_LOCAL,
    )
)


def every_ticks() -> dict[str, int]:
    """Each streamed topic's period in tip ticks (the sim's rates)."""
    tip_hz = SIM["tip_rate_hz"]
    per = {t: round(tip_hz * SIM["control_dt_s"]) for t in PER_PERIOD}
    per[contract.TIP_STATE] = 1
    per[contract.MARKERS] = round(tip_hz / SIM["marker_rate_hz"])
    per[contract.JOINT_STATES] = per[contract.TF] = round(tip_hz / SIM["state_rate_hz"])
    return per


def write_trial_bag(path: Path, duration_s: float) -> dict[str, int]:
    """A bag of ``duration_s`` of a trial's topics at the sim's rates (each topic's default
    message, reliable; the URDF and the static frames once, latched); its counts per
    topic."""
    per = every_ticks()
    writer = BagWriter(path)
    payload = {}
    for topic in (*ONCE, *per):
        writer.add_topic(
            TopicInfo(topic, contract.TOPIC_TYPES[topic], [LATCHED if topic in ONCE else RELIABLE])
        )
        payload[topic] = serialize_message(message_class(contract.TOPIC_TYPES[topic])())
    counts = dict.fromkeys(payload, 0)
    for topic in ONCE:
        writer.write(topic, payload[topic], 0)
        counts[topic] += 1
    for k in range(round(duration_s * 1e9 / TIP_DT_NS)):
        for topic, every in per.items():
            if k % every == 0:
                writer.write(topic, payload[topic], k * TIP_DT_NS)
                counts[topic] += 1
    writer.close()
    return counts
