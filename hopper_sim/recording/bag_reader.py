"""Read rosbag2 MCAP bags (a bag directory or a bare .mcap), tolerating damage (no rclpy).

Reading is a streaming pass over each file's records with chunk CRCs checked, so a file
cut short by a SIGKILL or damaged in the middle still yields every message before the
damage; the report says whether the bag was complete and, if not, where reading stopped.
``strict=True`` raises ``BagError`` instead of returning a partial result.
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path

import yaml
from mcap.records import Channel, Footer, Message, Metadata, Schema
from mcap.stream_reader import StreamReader

from hopper_sim.recording.bag_writer import CUSTOM_DATA_RECORD

RECORD_SIZE_LIMIT = 256 * 2**20  # a larger record length is damage, not data
MCAP_MAGIC = b"\x89MCAP0\r\n"


class BagError(Exception):
    """The bag cannot be read (or, with strict=True, is not complete)."""


@dataclass
class BagTopic:
    name: str
    type: str
    definition: str
    offered_qos_profiles: str  # YAML, as stored in the channel metadata
    type_hash: str

    @property
    def offered_qos(self) -> list[dict]:
        """The offered QoS profiles as dicts; [] where the channel's YAML is damaged (not
        YAML, not a list of mappings): the topic is then played and rewritten best-effort,
        volatile, never a traceback."""
        try:
            profiles = yaml.safe_load(self.offered_qos_profiles or "[]")
        except (yaml.YAMLError, ValueError, RecursionError):
            return []
        if not isinstance(profiles, list):
            return []
        return [p for p in profiles if isinstance(p, dict)]


@dataclass
class BagMessage:
    topic: BagTopic
    log_time_ns: int
    data: bytes


@dataclass
class ReadReport:
    files: list[str] = field(default_factory=list)
    messages: int = 0
    complete: bool = True
    problems: list[str] = field(default_factory=list)
    custom_data: dict = field(default_factory=dict)

    def describe(self) -> str:
        state = "complete" if self.complete else "PARTIAL: " + "; ".join(self.problems)
        return f"{self.messages} messages from {len(self.files)} file(s), {state}"


def bag_files(path: str | Path) -> list[Path]:
    p = Path(path)
    if p.is_file():
        return [p]
    if not p.is_dir():
        raise BagError(f"{p}: no such bag (neither a directory nor a file)")
    files = _listed_files(p)
    if files:
        return files
    files = sorted(p.glob("*.mcap"), key=_split_index)
    if not files:
        raise BagError(f"{p}: no .mcap files in this directory")
    return files


def _listed_files(bag_dir: Path) -> list[Path]:
    """The files metadata.yaml lists, if it can be read and every one exists; else []
    (the caller falls back to the .mcap files themselves): a damaged metadata.yaml (not
    UTF-8, not YAML, another shape) never stops a bag from being read."""
    try:
        info = yaml.safe_load((bag_dir / "metadata.yaml").read_bytes().decode())
        names = info["rosbag2_bagfile_information"]["relative_file_paths"]
        files = [bag_dir / n for n in names if isinstance(n, str) and Path(n).name == n]
        if files and len(files) == len(names) and all(f.is_file() for f in files):
            return files
    except (OSError, ValueError, yaml.YAMLError, KeyError, TypeError, RecursionError):
        pass  # ValueError: not UTF-8 (UnicodeDecodeError), or a YAML timestamp out of range
    return []


def _split_index(f: Path) -> tuple[int, str]:
    stem = f.stem.rsplit("_", 1)
    return (int(stem[1]) if len(stem) == 2 and stem[1].isdigit() else 0, f.name)


def read_bag(
    path: str | Path, report: ReadReport | None = None, strict: bool = False
) -> Iterator[BagMessage]:
    """Every readable message of the bag in file order (log time order)."""
    report = report if report is not None else ReadReport()
    for f in bag_files(path):
        report.files.append(f.name)
        yield from _read_file(f, report)
    if strict and not report.complete:
        raise BagError(f"{path}: {report.describe()}")


def _read_file(path: Path, report: ReadReport) -> Iterator[BagMessage]:
    schemas: dict[int, Schema] = {}
    topics: dict[int, BagTopic] = {}
    footer = False
    try:
        with open(path, "rb") as fh:
            magic = fh.read(len(MCAP_MAGIC))
    except OSError as e:
        raise BagError(f"{path}: cannot read: {e.strerror}") from None
    if magic != MCAP_MAGIC:
        raise BagError(f"{path}: not an MCAP file (no MCAP magic at its start)")
    try:
        with open(path, "rb") as fh:
            reader = StreamReader(fh, validate_crcs=True, record_size_limit=RECORD_SIZE_LIMIT)
            for rec in reader.records:
                if isinstance(rec, Schema):
                    schemas[rec.id] = rec
                elif isinstance(rec, Channel):
                    topics[rec.id] = _topic(rec, schemas)
                elif isinstance(rec, Message):
                    topic = topics.get(rec.channel_id)
                    if topic is None:
                        raise BagError(f"message on unknown channel {rec.channel_id}")
                    report.messages += 1
                    yield BagMessage(topic, rec.log_time, rec.data)
                elif isinstance(rec, Metadata) and rec.name == "rosbag2":
                    _custom(rec, report)
                elif isinstance(rec, Metadata) and rec.name == CUSTOM_DATA_RECORD:
                    report.custom_data = {**dict(rec.metadata), **report.custom_data}
                elif isinstance(rec, Footer):
                    footer = True
    except BagError as e:
        report.problems.append(f"{path.name}: {e}")
    except Exception as e:  # any decoding failure ends the readable part of this file
        kind = type(e).__name__
        report.problems.append(
            f"{path.name}: stopped after {report.messages} messages: {kind}: {e}"[:300]
        )
    if not footer and not report.problems:
        report.problems.append(f"{path.name}: no footer (the writer did not finish)")
    if report.problems:
        report.complete = False


def _topic(ch: Channel, schemas: dict[int, Schema]) -> BagTopic:
    schema = schemas.get(ch.schema_id)
    if schema is None:
        raise BagError(f"channel {ch.topic} refers to unknown schema {ch.schema_id}")
    return BagTopic(
        ch.topic,
        schema.name,
        schema.data.decode(errors="replace"),
        ch.metadata.get("offered_qos_profiles", ""),
        ch.metadata.get("topic_type_hash", ""),
    )


def _custom(rec: Metadata, report: ReadReport) -> None:
    try:
        info = yaml.safe_load(rec.metadata.get("serialized_metadata", "")) or {}
        report.custom_data = dict(info.get("custom_data") or {})
    except (yaml.YAMLError, AttributeError, TypeError, ValueError):
        pass
