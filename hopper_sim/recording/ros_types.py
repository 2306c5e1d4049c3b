"""ROS-side helpers for recording and replay: message classes by name, QoS as rosbag2
writes it."""

from __future__ import annotations

import importlib

from rclpy.duration import Infinite
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

from hopper_sim.recording.msg_definitions import split_type

# rosbag2 writes an infinite duration as the largest rmw_time_t it stores
_INFINITE = {"sec": 2147483647, "nsec": 4294967295}


def message_class(type_name: str):
    """'pkg/msg/Type' -> the generated Python class."""
    pkg, name = split_type(type_name)
    return getattr(importlib.import_module(f"{pkg}.msg"), name)


def _duration(d) -> dict:
    if d == Infinite or d.nanoseconds >= 2**63 - 1:
        return dict(_INFINITE)
    ns = d.nanoseconds
    return {"sec": ns // 10**9, "nsec": ns % 10**9}


def qos_to_dict(q: QoSProfile) -> dict:
    """A QoS profile in rosbag2 v9 metadata form (lower-case policy names)."""
    return {
        "history": q.history.name.lower(),
        "depth": q.depth,
        "reliability": q.reliability.name.lower(),
        "durability": q.durability.name.lower(),
        "deadline": _duration(q.deadline),
        "lifespan": _duration(q.lifespan),
        "liveliness": q.liveliness.name.lower(),
        "liveliness_lease_duration": _duration(q.liveliness_lease_duration),
        "avoid_ros_namespace_conventions": bool(q.avoid_ros_namespace_conventions),
    }


def qos_from_dicts(profiles: list[dict], depth: int = 1000, keep_all: bool = False) -> QoSProfile:
    """A QoS that matches every offered profile: reliable / transient local only if all
    publishers offer it (as rosbag2 adapts its subscriptions and replays). ``keep_all``:
    a subscription that keeps every sample it received until it is taken (a recorder
    behind its publishers must not have its backlog overwritten)."""
    reliable = bool(profiles) and all(p.get("reliability") == "reliable" for p in profiles)
    latched = bool(profiles) and all(p.get("durability") == "transient_local" for p in profiles)
    return QoSProfile(
        depth=depth,
        history=HistoryPolicy.KEEP_ALL if keep_all else HistoryPolicy.KEEP_LAST,
        reliability=ReliabilityPolicy.RELIABLE if reliable else ReliabilityPolicy.BEST_EFFORT,
        durability=DurabilityPolicy.TRANSIENT_LOCAL if latched else DurabilityPolicy.VOLATILE,
    )


def new_topics(node, known, wanted) -> list[tuple[str, str, list[dict], str]]:
    """Topics on ``node``'s graph not in ``known`` that ``wanted(topic)`` accepts and that
    have a publisher now: (topic, type name, each publisher's QoS as a dict, the type
    hash). The recorder and the Foxglove bridge discover the graph through this."""
    out = []
    for topic, types in node.get_topic_names_and_types():
        if topic in known or not wanted(topic):
            continue
        pubs = node.get_publishers_info_by_topic(topic)
        if pubs:
            offered = [qos_to_dict(i.qos_profile) for i in pubs]
            out.append((topic, types[0], offered, str(pubs[0].topic_type_hash)))
    return out
