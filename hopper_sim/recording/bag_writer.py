"""A rosbag2 bag directory as Jazzy's rosbag2 (storage ``mcap``) writes it (no rclpy).

    <bag>/<name>_0.mcap [, <name>_1.mcap ...]   profile "ros2", one chunked MCAP per split
    <bag>/metadata.yaml                          rosbag2_bagfile_information, version 9

Per channel: schema ``pkg/msg/Type`` (``ros2msg``, full definition with dependencies),
message encoding ``cdr``, metadata ``offered_qos_profiles`` (YAML) and
``topic_type_hash`` (RIHS01). Each file ends with a ``rosbag2`` metadata record holding
``serialized_metadata``. Payloads are written as received (serialized CDR), never
re-serialized; ``log_time`` is the caller's (sim) time, kept monotonic per file.

The MCAP records are written by foxglove-sdk's writer (the Rust ``mcap`` crate): 1.7 us
a message of a trial's own against 5.0 us for the pure-Python ``mcap`` writer (zstd level
1 against 3, files 2 % larger), ~2 % of a composed trial with every stream
(docs/performance.md). A channel's records go into a file with its first message there
(the Rust writer's way; a topic without messages is still in metadata.yaml, with its
count 0). The SDK keeps every ``Channel`` in a registry of its own for the life of the
process (for its topic-named ``log``): a bag writer's ~15 small channel objects are not
freed when it closes.
"""

from __future__ import annotations

import enum
import errno
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from pathlib import Path

import foxglove
import yaml
from foxglove.mcap import MCAPCompression, MCAPWriteOptions

from hopper_sim.recording.msg_definitions import full_definition

ROSBAG2_VERSION = 9
CHUNK_SIZE_BYTES = 1024 * 1024
CUSTOM_DATA_RECORD = "hopper_custom_data"  # MCAP metadata record: the run's custom data


@dataclass
class TopicInfo:
    name: str
    type: str  # pkg/msg/Type
    offered_qos_profiles: list[dict] = field(default_factory=list)
    type_hash: str = ""  # RIHS01_...
    definition: str | None = None  # ros2msg schema text; None = from the installed .msg files


@dataclass
class _FileStats:
    path: str
    start_ns: int | None = None
    end_ns: int = 0
    count: int = 0


class _File:
    """The file the MCAP writer writes through. A failed write is kept (``error``, the
    OSError itself: the writer would only say "I/O error", not whether the disk is full)
    and not passed on: from then on, and once ``dropped``, the writer writes into nothing
    (positions counted, no bytes), so it never sees a failure. Why: after one, foxglove-sdk's
    writer (mcap 0.26) refuses every later call and its close panics on the file's position
    (an uncatchable ``PanicException``); a file left as it was last flushed is what a failed
    or abandoned bag should be."""

    def __init__(self, path: Path):
        self.stream = open(path, "wb", buffering=0)  # the writer buffers (8 KiB) itself
        self.error: OSError | None = None
        self.dropped = False
        self._pos = self._end = 0

    def _live(self) -> bool:
        return self.error is None and not self.dropped

    def write(self, data) -> int:
        n = len(data)
        if self._live():
            try:
                n = self.stream.write(data)  # may be short: the writer writes the rest
            except OSError as e:
                self.error, n = e, len(data)
        self._pos += n
        self._end = max(self._end, self._pos)
        return n

    def seek(self, offset: int, whence: int = 0) -> int:
        pos = (offset, self._pos + offset, self._end + offset)[whence]
        if self._live():
            try:
                self.stream.seek(pos)
            except OSError as e:
                self.error = e
        self._pos = pos
        return pos

    def tell(self) -> int:
        return self._pos

    def flush(self) -> None:
        pass  # unbuffered


def dump_qos_yaml(profiles: list[dict]) -> str:
    return yaml.safe_dump(profiles, sort_keys=False, default_flow_style=False)


class Compression(enum.Enum):
    """The MCAP chunk compression (recorder_node.yaml ``compression``)."""

    ZSTD = "zstd"
    NONE = "none"


_MCAP_COMPRESSION = {Compression.ZSTD: MCAPCompression.Zstd, Compression.NONE: None}


class BagWriter:
    def __init__(
        self,
        bag_dir: str | Path,
        compression: str | Compression = Compression.ZSTD,
        max_file_bytes: int = 0,
        max_file_duration_ns: int = 0,
        custom_data: dict[str, str] | None = None,
    ):
        self.dir = Path(bag_dir)
        if self.dir.exists() and any(self.dir.glob("*.mcap")):
            raise FileExistsError(f"bag directory {self.dir} already holds a bag")
        self.dir.mkdir(parents=True, exist_ok=True)
        self.name = self.dir.name
        self.compression = _MCAP_COMPRESSION[Compression(compression)]
        self.max_bytes, self.max_duration = max_file_bytes, max_file_duration_ns
        self.custom_data = dict(custom_data or {})
        self.topics: dict[str, TopicInfo] = {}
        self.counts: dict[str, int] = {}
        self.files: list[_FileStats] = []
        # The channels live in a context of the writer's own (not the process's global
        # one, which a live viewer may serve), across the files of a split bag.
        self._context = foxglove.Context()
        self._channels: dict[str, foxglove.Channel] = {}
        # topic -> the channel's log(data, log_time ns) in the SDK's compiled core: its
        # Python wrapper (a JSON and str check around it) cost ~0.3 us of ~0.7 a message
        self._log: dict[str, Callable[[bytes, int], None]] = {}
        self._writer = None
        self._file: _File | None = None
        self._last_log = 0
        self._open_file()

    # ------------------------------------------------------------------ files
    def _open_file(self) -> None:
        path = self.dir / f"{self.name}_{len(self.files)}.mcap"
        self._file = _File(path)
        options = MCAPWriteOptions(
            compression=self.compression,
            profile="ros2",
            chunk_size=CHUNK_SIZE_BYTES,
            compression_level=1,  # 1.7 us a message against 2.2 at zstd's default 3, 2 % larger
            compression_threads=0,  # on the writing thread: two trials share two cores
            calculate_chunk_crcs=True,
        )
        self._writer = foxglove.open_mcap(self._file, context=self._context, writer_options=options)
        if self.custom_data:
            # At the start of every file, so a bag whose writer died keeps it (recover).
            self._writer.write_metadata(CUSTOM_DATA_RECORD, self.custom_data)
        self._raise_failure()
        self.files.append(_FileStats(path.name))

    def _close_file(self) -> None:
        self._writer.write_metadata("rosbag2", {"serialized_metadata": self._metadata_yaml(False)})
        self._writer.close()
        self._raise_failure()
        self._writer = None
        self._file.stream.close()

    def _raise_failure(self) -> None:
        """Raise the OSError a write of the writer met (a full disk), if one did."""
        if self._file.error is not None:
            raise self._file.error

    # ------------------------------------------------------------------ writing
    def add_topic(self, info: TopicInfo) -> None:
        """LookupError for a type whose definition is not installed, before anything is
        kept."""
        if info.name in self.topics:
            return
        if info.definition is None:
            info = replace(info, definition=full_definition(info.type))
        schema = foxglove.Schema(name=info.type, encoding="ros2msg", data=info.definition.encode())
        self._channels[info.name] = foxglove.Channel(
            info.name,
            message_encoding="cdr",
            schema=schema,
            metadata={
                "offered_qos_profiles": dump_qos_yaml(info.offered_qos_profiles),
                "topic_type_hash": info.type_hash,
            },
            context=self._context,
        )
        self._log[info.name] = self._channels[info.name].base.log
        self.topics[info.name] = info
        self.counts[info.name] = 0

    def write(self, topic: str, data: bytes, log_time_ns: int) -> None:
        """One message; OSError if the file could not be written (a full disk)."""
        cur = self.files[-1]
        log_time_ns = max(int(log_time_ns), self._last_log)
        roll = (self.max_bytes and self._file.tell() >= self.max_bytes) or (
            self.max_duration
            and cur.start_ns is not None
            and log_time_ns - cur.start_ns >= self.max_duration
        )
        if roll and cur.count:
            self._close_file()
            self._open_file()
            cur = self.files[-1]
        # publish time = log time; a chunk the file could not take is its error, raised here
        self._log[topic](data, log_time_ns)
        self._raise_failure()
        self._last_log = log_time_ns
        cur.start_ns = log_time_ns if cur.start_ns is None else cur.start_ns
        cur.end_ns = log_time_ns
        cur.count += 1
        self.counts[topic] += 1

    def write_many(self, messages: list[tuple[str, bytes, int]]) -> None:
        """``write`` of each (topic, data, log time ns), in order, with less Python per
        message (~1 us of ~3); one at a time when files split (each may start a file).
        OSError (a full disk) after the messages: those after the failure are lost, but
        counted; the bag is then to be abandoned (its metadata would be wrong)."""
        if self.max_bytes or self.max_duration:
            for topic, data, log_time_ns in messages:
                self.write(topic, data, log_time_ns)
            return
        if not messages:
            return
        log, counts, last = self._log, self.counts, self._last_log
        cur = self.files[-1]
        for topic, data, log_time_ns in messages:
            last = max(log_time_ns, last)
            log[topic](data, last)
            counts[topic] += 1
        first = max(messages[0][2], self._last_log)
        cur.start_ns = first if cur.start_ns is None else cur.start_ns
        cur.end_ns = self._last_log = last
        cur.count += len(messages)
        self._raise_failure()

    def flush(self) -> None:
        """Close the open chunk and push it to the file: readable even after a SIGKILL."""
        if self._writer is not None:
            self._writer.flush()
            self._raise_failure()

    @staticmethod
    def failure(e: OSError) -> str:
        """What a write error means for a bag: 'disk full' or 'cannot write'."""
        return "disk full" if e.errno == errno.ENOSPC else "cannot write"

    def abandon(self) -> None:
        """Give up the open file as it stands (e.g. the disk is full): no footer, no
        metadata; what was flushed stays readable. Errors closing it are ignored."""
        file, writer, self._writer = self._file, self._writer, None
        if file is None:
            return
        file.dropped = True  # the writer's close writes nothing more
        if writer is not None:
            writer.close()
        try:
            file.stream.close()
        except OSError:
            pass

    def close(self) -> Path:
        if self._writer is not None:
            self._close_file()
        for channel in self._channels.values():
            channel.close()
        (self.dir / "metadata.yaml").write_text(self._metadata_yaml(True))
        return self.dir

    # ------------------------------------------------------------------ metadata
    def _metadata_yaml(self, top_level: bool) -> str:
        info = bag_metadata(self.topics.values(), self.counts, self.files, self.custom_data)
        doc = {"rosbag2_bagfile_information": info} if top_level else info
        return yaml.safe_dump(doc, sort_keys=False, default_flow_style=False)


def bag_metadata(
    topics, counts: dict[str, int], files: list[_FileStats], custom_data: dict[str, str]
) -> dict:
    starts = [f.start_ns for f in files if f.start_ns is not None]
    start = min(starts) if starts else 0
    end = max((f.end_ns for f in files), default=0)
    return {
        "version": ROSBAG2_VERSION,
        "storage_identifier": "mcap",
        "duration": {"nanoseconds": max(0, end - start)},
        "starting_time": {"nanoseconds_since_epoch": start},
        "message_count": sum(counts.values()),
        "topics_with_message_count": [
            {
                "topic_metadata": {
                    "name": t.name,
                    "type": t.type,
                    "serialization_format": "cdr",
                    "offered_qos_profiles": t.offered_qos_profiles,
                    "type_description_hash": t.type_hash,
                },
                "message_count": counts.get(t.name, 0),
            }
            for t in topics
        ],
        "compression_format": "",
        "compression_mode": "",
        "relative_file_paths": [f.path for f in files],
        "files": [
            {
                "path": f.path,
                "starting_time": {"nanoseconds_since_epoch": f.start_ns or 0},
                "duration": {"nanoseconds": max(0, f.end_ns - (f.start_ns or 0))},
                "message_count": f.count,
            }
            for f in files
        ],
        "custom_data": custom_data or None,
        "ros_distro": "jazzy",
    }
