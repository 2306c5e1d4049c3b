"""What a bag holds (no rclpy): its counts, extent and QoS (``scan``), and the text
``hopper-bag info`` prints: ``ros2 bag info``'s, then the project's own lines.
"""

from __future__ import annotations

from collections import Counter
from pathlib import Path

import yaml

from hopper_sim.common import contract
from hopper_sim.recording.bag_directory import (
    BagError,
    MetadataError,
    bag_files,
    load_metadata,
    load_yaml,
)
from hopper_sim.recording.bag_reader import ReadReport, tally_bag


def info(path: str | Path) -> tuple[ReadReport, Counter]:
    """What reading ``path`` found and its counts per (topic, type)."""
    report, counts, _extent = scan(path)
    return report, counts


# The topics whose log time must follow their sim stamp (the header's, /clock's value).
STAMPED = (contract.CLOCK, contract.GOAL_DISTANCE)


def scan(path: str | Path) -> tuple[ReadReport, Counter, dict]:
    """Counts per (topic, type), the first and last log time (ns), each topic's QoS and
    the log time furthest from its message's sim stamp (``STAMPED``): (|offset| ns,
    topic, stamp ns, log time ns), or None."""
    report = ReadReport()
    tally = tally_bag(path, STAMPED, report)
    recorded = {name for name, _type in tally.counts}  # the topics with a message
    extent = {
        "start_ns": tally.start_ns,
        "end_ns": tally.end_ns,
        "qos": {n: _qos_words(tally.topics[n].offered_qos_profiles) for n in recorded},
        "clock_off": tally.furthest,
    }
    return report, tally.counts, extent


def _qos_words(offered: str) -> str:
    """'reliable, transient_local' from a rosbag2 offered_qos_profiles YAML (the first
    publisher's; depth is not part of what a publisher offers)."""
    try:
        q = (load_yaml(offered) or [{}])[0]
        return f"{q.get('reliability', '?')}, {q.get('durability', '?')}"
    except (yaml.YAMLError, IndexError, KeyError, TypeError, AttributeError):
        return "?"


def _chunk_compression(files: list[Path]) -> str:
    """The chunk compression of a complete MCAP file ('?' where its summary is unreadable)."""
    from mcap.reader import make_reader

    kinds = set()
    for f in files:
        try:
            with open(f, "rb") as fh:
                summary = make_reader(fh).get_summary()
            kinds |= {c.compression or "none" for c in summary.chunk_indexes} if summary else set()
        except Exception:  # a damaged file: its summary cannot be read
            kinds.add("?")
    return ", ".join(sorted(kinds)) or "none"


def info_text(bag: Path, topic_names: bool = False) -> tuple[str, ReadReport]:
    """The text ``hopper-bag info`` prints of ``bag`` and what reading it found: as
    ``ros2 bag info`` prints it (Jazzy's fields and layout: ``Files:``, ``Bag size:``,
    ..., ``Topic information: Topic: T | Type: ... | Count: N | Serialization Format:
    cdr``, ``Service:``), then the project's own lines: the chunk compression, each
    topic's offered QoS and whether the bag is complete. ``topic_names``: the topic names
    alone, one a line (``ros2 bag info -t``). BagError: nothing readable."""
    report, counts, extent = scan(bag)
    if not counts and not report.complete:
        raise BagError(f"{bag}: no readable message ({report.describe()})")
    topics = _topic_rows(bag, counts)
    if topic_names:
        return "\n".join(name for name, _type, _n in topics) + "\n", report
    files = bag_files(bag)
    text = rosbag2_info(files, _bag_size(bag), extent, topics, _distro(bag))
    return text + _extras(files, extent, topics, report), report


INDENT = " " * 19  # rosbag2's: its longest field name ("Topic information: ")


def rosbag2_info(files, size: int, extent: dict, topics, distro: str) -> str:
    """The text ``ros2 bag info`` prints (Jazzy's ``format_bag_meta_data``): a blank line
    first; times as local dates and s.ns; sizes in B/KiB/MiB/GiB; services: none (the
    project records no service)."""
    start, end = extent["start_ns"] or 0, extent["end_ns"] or 0
    rows = [
        f"Topic: {n} | Type: {t} | Count: {c} | Serialization Format: cdr" for n, t, c in topics
    ]
    names = [f.name for f in files]
    lines = [
        "",
        "Files:             " + f"\n{INDENT}".join(names),
        f"Bag size:          {_file_size(size)}",
        "Storage id:        mcap",
        f"ROS Distro:        {distro}",
        f"Duration:          {_seconds(end - start)}s",
        f"Start:             {_time_point(start)}",
        f"End:               {_time_point(end)}",
        f"Messages:          {sum(c for _n, _t, c in topics)}",
        "Topic information: " + f"\n{INDENT}".join(rows),
        "Service:           0",
        "Service information: ",
    ]
    return "\n".join(lines) + "\n"


def _seconds(ns: int) -> str:
    return f"{ns // 10**9}.{ns % 10**9:09d}"


def _time_point(ns: int) -> str:
    """'Jan  1 1970 01:00:04.990000000 (4.990000000)': local time, as rosbag2."""
    import time

    t = time.localtime(ns // 10**9)
    frac = f"{ns % 10**9:09d}"
    return f"{time.strftime('%b %e %Y', t)} {time.strftime('%H:%M:%S', t)}.{frac} ({_seconds(ns)})"


def _file_size(size: int) -> str:
    """rosbag2's: B without a decimal, then KiB, MiB, GiB, TiB with one."""
    value, units = float(size), ["B", "KiB", "MiB", "GiB", "TiB"]
    i = 0
    while value >= 1024 and i < 4:
        value, i = value / 1024, i + 1
    return f"{value:.{0 if i == 0 else 1}f} {units[i]}"


def _bag_size(bag: Path) -> int:
    """rosbag2's bag size: the files directly in the bag directory (not its
    subdirectories), or the one file."""
    if bag.is_file():
        return bag.stat().st_size
    return sum(f.stat().st_size for f in bag.iterdir() if f.is_file())


def _distro(bag: Path) -> str:
    """metadata.yaml's ``ros_distro`` ('unknown' without one, as rosbag2)."""
    try:
        distro = load_metadata(bag).get("ros_distro") if bag.is_dir() else None
    except MetadataError:
        distro = None
    return distro if isinstance(distro, str) and distro else "unknown"


def _topic_rows(bag: Path, counts: Counter) -> list[tuple[str, str, int]]:
    """(name, type, count) by name: the topics with messages, and those metadata.yaml
    lists without any (rosbag2 lists every topic its recorder took, 0 for a silent one)."""
    rows = {name: (name, typ, n) for (name, typ), n in counts.items()}
    try:
        listed = load_metadata(bag)["topics_with_message_count"] if bag.is_dir() else []
    except MetadataError:
        listed = []
    for entry in listed:
        meta = entry.get("topic_metadata") if isinstance(entry, dict) else None
        name = meta.get("name") if isinstance(meta, dict) else None
        if isinstance(name, str) and name not in rows:
            rows[name] = (name, str(meta.get("type", "?")), 0)
    return [rows[n] for n in sorted(rows)]


def _extras(files, extent: dict, topics, report: ReadReport) -> str:
    """The project's lines under rosbag2's: what ``ros2 bag info`` does not say."""
    qos = [f"{n}: {extent['qos'].get(n, '-')}" for n, _t, _c in topics]
    lines = [
        "",
        "Log time:          sim time (the recorder runs with use_sim_time)",
        f"Chunk compression: {_chunk_compression(files)}",
        "Offered QoS:       " + f"\n{INDENT}".join(qos),
        f"Read:              {report.describe()}",
    ]
    return "\n".join(lines) + "\n"
