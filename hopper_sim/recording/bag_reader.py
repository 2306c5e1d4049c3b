"""Read rosbag2 MCAP bags (a bag directory or a bare .mcap), tolerating damage (no rclpy).

Reading is a streaming pass over each file's records with chunk CRCs checked, so a file
cut short by a SIGKILL or damaged in the middle still yields every message before the
damage; the report says whether the bag was complete and, if not, where reading stopped.
``strict=True`` raises ``BagError`` instead of returning a partial result.

A bag directory read whole is also held against its ``metadata.yaml``
(``bag_directory.check_metadata``): the report's ``metadata`` says what is wrong with it,
if anything: ``hopper-bag check`` fails such a bag, the other readers go on from the MCAP
files with a warning, and ``hopper-bag recover`` writes a new one.
"""

from __future__ import annotations

import struct
from collections import Counter
from collections.abc import Iterator
from dataclasses import dataclass, field
from io import BytesIO
from pathlib import Path

import yaml
from mcap.data_stream import ReadDataStream
from mcap.opcode import Opcode
from mcap.records import Channel, Chunk, Footer, Message, Metadata, Schema
from mcap.stream_reader import StreamReader, get_chunk_data_stream

from hopper_sim.recording.bag_directory import BagError, bag_files, check_metadata, load_yaml
from hopper_sim.recording.bag_writer import CUSTOM_DATA_RECORD

RECORD_SIZE_LIMIT = 256 * 2**20  # a larger record length is damage, not data
MCAP_MAGIC = b"\x89MCAP0\r\n"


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
            profiles = load_yaml(self.offered_qos_profiles or "[]")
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
    file_counts: Counter = field(default_factory=Counter)  # file name -> messages read
    topic_counts: Counter = field(default_factory=Counter)  # topic -> messages read
    # What is wrong with the bag directory's metadata.yaml ("<path>: what"), "" when
    # nothing is or when it was not held against the MCAP files (a bare .mcap, a partial
    # read: the damage to the MCAP files is then the report's problem)
    metadata: str = ""

    def describe(self) -> str:
        state = "complete" if self.complete else "PARTIAL: " + "; ".join(self.problems)
        return f"{self.messages} messages from {len(self.files)} file(s), {state}"

    def metadata_warning(self) -> str:
        """The tolerant readers' one line about a damaged metadata.yaml ("" if none)."""
        return f"{self.metadata}; read the MCAP files directly" if self.metadata else ""


def read_bag(
    path: str | Path,
    report: ReadReport | None = None,
    strict: bool = False,
    tally: Tally | None = None,
) -> Iterator[BagMessage]:
    """Every readable message of the bag in file order (log time order); with ``tally``
    (``tally_bag``'s), none: each is counted into it instead."""
    report = report if report is not None else ReadReport()
    for f in bag_files(path):
        report.files.append(f.name)
        yield from _read_file(f, report, tally)
    if report.complete and Path(path).is_dir():
        report.metadata = check_metadata(Path(path), report)
    if strict and not report.complete:
        raise BagError(f"{path}: {report.describe()}")


@dataclass
class Tally:
    """What ``tally_bag`` counts of a bag's messages without handing any over: per
    (topic, type), the first and last log time (ns), and of the ``stamped`` topics (their
    CDR leading with a sim stamp: a header's or /clock's) the message whose log time is
    furthest from its stamp, as (|log time - stamp| ns, topic, stamp ns, log time ns)."""

    stamped: frozenset[str] = frozenset()
    counts: Counter = field(default_factory=Counter)
    start_ns: int | None = None
    end_ns: int | None = None
    furthest: tuple | None = None
    topics: dict[str, BagTopic] = field(default_factory=dict)  # every topic seen, by name

    def stamp(self, topic: str, stamp_ns: int, log_time_ns: int) -> None:
        off = (abs(log_time_ns - stamp_ns), topic)
        if self.furthest is None or off > self.furthest[:2]:
            self.furthest = (*off, stamp_ns, log_time_ns)


def tally_bag(path: str | Path, stamped=(), report: ReadReport | None = None) -> Tally:
    """``read_bag``'s pass over the bag (the same damage found, the same ``report``, the
    metadata.yaml held to the files), every message counted where it lies, not handed
    over: a check's pass over a 250 s trial's 96,262 messages in 0.17 s against 0.28."""
    report = report if report is not None else ReadReport()
    tally = Tally(frozenset(stamped))
    for _ in read_bag(path, report, tally=tally):
        pass  # nothing comes: every message is tallied
    return tally


def _read_file(path: Path, report: ReadReport, tally: Tally | None) -> Iterator[BagMessage]:
    schemas: dict[int, Schema] = {}
    topics: dict[int, BagTopic] = {}
    per_channel: Counter = Counter()  # counted by id, named at the end: less per message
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
            reader = _StreamReader(
                fh, emit_chunks=True, validate_crcs=True, record_size_limit=RECORD_SIZE_LIMIT
            )
            counted = None if tally is None else _Counted(topics, per_channel, tally, report)
            for rec in _records(reader, counted):
                if type(rec) is tuple:  # a message: (channel id, log time, data)
                    cid, log_time, data = rec
                    topic = topics.get(cid)
                    if topic is None:
                        raise BagError(f"message on unknown channel {cid}")
                    report.messages += 1
                    per_channel[cid] += 1
                    if counted is None:
                        yield BagMessage(topic, log_time, data)
                    else:
                        counted.add(topic, log_time, data)
                elif isinstance(rec, Schema):
                    schemas[rec.id] = rec
                elif isinstance(rec, Channel):
                    topics[rec.id] = _topic(rec, schemas)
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
    report.file_counts[path.name] += sum(per_channel.values())
    for cid, n in per_channel.items():
        report.topic_counts[topics[cid].name] += n
        if tally is not None:
            tally.counts[(topics[cid].name, topics[cid].type)] += n
    if tally is not None:
        for t in topics.values():  # a name's first channel, as the messages give it
            tally.topics.setdefault(t.name, t)
    if not footer and not report.problems:
        report.problems.append(f"{path.name}: no footer (the writer did not finish)")
    if report.problems:
        report.complete = False


class _StreamReader(StreamReader):
    """mcap's stream reader, its message indexes skipped whole: nothing here reads them,
    and parsed they were a sixth of reading a bag (their bytes still go into the data
    section's CRC)."""

    def _read_record(self, opcode: int, length: int):
        if opcode == Opcode.MESSAGE_INDEX:
            self._stream.read(length)
            return None
        return super()._read_record(opcode, length)


def _records(reader: StreamReader, counted: _Counted | None = None) -> Iterator:
    """The reader's records, each chunk's records in its place (``_chunk_records``); every
    message, in a chunk or not, as (channel id, log time, data); with ``counted``, a
    chunk's messages are counted into it, not given."""
    for rec in reader.records:
        if isinstance(rec, Chunk):
            yield from _chunk_records(rec, counted)
        elif isinstance(rec, Message):  # outside a chunk (an unchunked MCAP file)
            yield rec.channel_id, rec.log_time, rec.data
        else:
            yield rec


_RECORD = struct.Struct("<BQ")  # a record's opcode and length
_MESSAGE = struct.Struct("<HIQQ")  # a message's channel id, sequence, log and publish time


class _Counted:
    """A file's messages counted where they lie (``tally_bag``): into ``per_channel`` (by
    channel id, as ``_read_file`` counts) and ``tally``; ``topics``: the file's, by id."""

    def __init__(self, topics: dict, per_channel: Counter, tally: Tally, report: ReadReport):
        self.topics, self.per_channel, self.tally, self.report = topics, per_channel, tally, report

    def add(self, topic: BagTopic, log_time: int, data: bytes) -> None:
        """One message outside a chunk (counted in the report and ``per_channel`` by the
        caller)."""
        self.span(log_time, log_time, 0)
        if topic.name in self.tally.stamped and len(data) >= 12:
            self.tally.stamp(topic.name, _stamp_at(data, 0), log_time)

    def span(self, first: int | None, last: int | None, messages: int) -> None:
        """Messages logged from ``first`` to ``last`` ns (None: none), ``messages`` of them
        still to count in the report."""
        self.report.messages += messages
        if first is not None:
            t = self.tally
            t.start_ns = first if t.start_ns is None else t.start_ns
            t.end_ns = last


def _stamp_at(data: bytes, pos: int) -> int:
    """The stamp leading the CDR message at ``data[pos:]`` (a header's or /clock's
    ``builtin_interfaces/Time``), ns: its encapsulation says the byte order."""
    order = _STAMP_LE if data[pos + 1] & 1 else _STAMP_BE
    sec, nsec = order.unpack_from(data, pos + 4)
    return sec * 10**9 + nsec


_STAMP_LE, _STAMP_BE = struct.Struct("<iI"), struct.Struct(">iI")


def _chunk_records(chunk: Chunk, counted: _Counted | None = None) -> Iterator:
    """The records of ``chunk``, its CRC checked first (as mcap does): a message unpacked
    at once into (channel id, log time, data) (~1 us, against ~8 field by field through
    mcap's stream: most of the time a check or an analysis spent reading a bag; a tuple,
    not mcap's Message, which cost a fifth of the rest), a schema or a channel as mcap
    reads it. With ``counted``, its messages are counted into it (``_counted``)."""
    stream, size = get_chunk_data_stream(chunk, validate_crc=True)
    data = stream.read(size) if size else b""
    if counted is not None:
        yield from _counted(data, size, counted)
        return
    pos = 0
    while pos < size:
        opcode, length = _RECORD.unpack_from(data, pos)
        pos += _RECORD.size
        end = pos + length
        if end > size:
            raise BagError(f"a record of {length} bytes runs past the end of its chunk")
        if opcode == Opcode.MESSAGE:
            if length < _MESSAGE.size:
                raise BagError(f"a message record of {length} bytes")
            channel_id, _sequence, log_time, _publish = _MESSAGE.unpack_from(data, pos)
            yield channel_id, log_time, data[pos + _MESSAGE.size : end]  # not mcap's Message
        elif opcode in (Opcode.SCHEMA, Opcode.CHANNEL):
            yield _definition(opcode, data[pos:end])
        pos = end


def _counted(data: bytes, size: int, counted: _Counted) -> Iterator:
    """A chunk's messages (its decompressed ``data``) counted where they lie into
    ``counted`` (no slice, no tuple handed on: a 250 s trial's check 0.17 s against
    0.28), its schemas and channels given; what was counted before any damage stays
    counted, as the messages given before it stay given."""
    topics, per_channel, tally = counted.topics, counted.per_channel, counted.tally
    stamped, at = tally.stamped, _RECORD.size + _MESSAGE.size
    pos = n = 0
    first = last = None
    try:
        while pos < size:  # the loop of _chunk_records, inline: a call a message is ~10 %
            opcode, length = _RECORD.unpack_from(data, pos)
            end = pos + _RECORD.size + length
            if end > size:
                raise BagError(f"a record of {length} bytes runs past the end of its chunk")
            if opcode == Opcode.MESSAGE:
                if length < _MESSAGE.size:
                    raise BagError(f"a message record of {length} bytes")
                cid, _sequence, last, _publish = _MESSAGE.unpack_from(data, pos + _RECORD.size)
                topic = topics.get(cid)
                if topic is None:
                    raise BagError(f"message on unknown channel {cid}")
                per_channel[cid] += 1
                n, first = n + 1, last if first is None else first
                if topic.name in stamped and end - pos - at >= 12:
                    tally.stamp(topic.name, _stamp_at(data, pos + at), last)
            elif opcode in (Opcode.SCHEMA, Opcode.CHANNEL):
                yield _definition(opcode, data[pos + _RECORD.size : end])
            pos = end
    finally:
        counted.span(first, last, n)


def _definition(opcode: int, record: bytes) -> Schema | Channel:
    return (Schema if opcode == Opcode.SCHEMA else Channel).read(ReadDataStream(BytesIO(record)))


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
        info = load_yaml(rec.metadata.get("serialized_metadata", "")) or {}
        report.custom_data = dict(info.get("custom_data") or {})
    except (yaml.YAMLError, AttributeError, TypeError, ValueError):
        pass


def bag_topics(path: str | Path) -> dict[str, BagTopic]:
    """The topics of a bag by name, from the summaries of its MCAP files (a name's first
    channel), without reading a message: what a player offers before it plays. A file
    without a readable summary (cut short, damaged) gives none here: its topics are
    known once its messages are read. BagError as ``bag_files``."""
    from mcap.reader import make_reader

    topics: dict[str, BagTopic] = {}
    for f in bag_files(path):
        try:
            with open(f, "rb") as fh:
                summary = make_reader(fh).get_summary()
        except Exception:  # a damaged file: no summary to read
            continue
        if summary is None:
            continue
        for cid in sorted(summary.channels):
            try:
                t = _topic(summary.channels[cid], summary.schemas)
            except BagError:
                continue
            topics.setdefault(t.name, t)
    return topics
