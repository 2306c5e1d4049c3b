"""A rosbag2 bag directory as Jazzy's rosbag2 (storage ``mcap``) writes it (no rclpy).

    <bag>/<name>_0.mcap [, <name>_1.mcap ...]   profile "ros2", one chunked MCAP per split
    <bag>/metadata.yaml                          rosbag2_bagfile_information, version 9

Per channel: schema ``pkg/msg/Type`` (``ros2msg``, full definition with dependencies),
message encoding ``cdr``, metadata ``offered_qos_profiles`` (YAML) and
``topic_type_hash`` (RIHS01). Each file ends with a ``rosbag2`` metadata record holding
``serialized_metadata``. Payloads are written as received (serialized CDR), never
re-serialized; ``log_time`` is the caller's (sim) time, kept monotonic per file.
"""

from __future__ import annotations

import errno
from dataclasses import dataclass, field, replace
from pathlib import Path

import yaml
from mcap.writer import CompressionType, Writer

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


def dump_qos_yaml(profiles: list[dict]) -> str:
    return yaml.safe_dump(profiles, sort_keys=False, default_flow_style=False)


class BagWriter:
    def __init__(
        self,
        bag_dir: str | Path,
        compression: str = "zstd",
        max_file_bytes: int = 0,
        max_file_duration_ns: int = 0,
        custom_data: dict[str, str] | None = None,
    ):
        self.dir = Path(bag_dir)
        if self.dir.exists() and any(self.dir.glob("*.mcap")):
            raise FileExistsError(f"bag directory {self.dir} already holds a bag")
        self.dir.mkdir(parents=True, exist_ok=True)
        self.name = self.dir.name
        self.compression = {"zstd": CompressionType.ZSTD, "none": CompressionType.NONE}[compression]
        self.max_bytes, self.max_duration = max_file_bytes, max_file_duration_ns
        self.custom_data = dict(custom_data or {})
        self.topics: dict[str, TopicInfo] = {}
        self.counts: dict[str, int] = {}
        self.files: list[_FileStats] = []
        self._writer: Writer | None = None
        self._stream = None
        self._channels: dict[str, int] = {}
        self._last_log = 0
        self._open_file()

    # ------------------------------------------------------------------ files
    def _open_file(self) -> None:
        path = self.dir / f"{self.name}_{len(self.files)}.mcap"
        self._stream = open(path, "wb")
        self._writer = Writer(
            self._stream,
            chunk_size=CHUNK_SIZE_BYTES,
            compression=self.compression,
            enable_crcs=True,
        )
        self._writer.start(profile="ros2", library="hopper rosbag2-compatible writer")
        if self.custom_data:
            # At the start of every file, so a bag whose writer died keeps it (recover).
            self._writer.add_metadata(CUSTOM_DATA_RECORD, self.custom_data)
        self._channels = {}
        self.files.append(_FileStats(path.name))
        for info in self.topics.values():
            self._register(info)

    def _register(self, info: TopicInfo) -> None:
        schema = self._writer.register_schema(
            name=info.type,
            encoding="ros2msg",
            data=(info.definition or full_definition(info.type)).encode(),
        )
        self._channels[info.name] = self._writer.register_channel(
            topic=info.name,
            message_encoding="cdr",
            schema_id=schema,
            metadata={
                "offered_qos_profiles": dump_qos_yaml(info.offered_qos_profiles),
                "topic_type_hash": info.type_hash,
            },
        )

    def _close_file(self) -> None:
        self._writer.add_metadata("rosbag2", {"serialized_metadata": self._metadata_yaml(False)})
        self._writer.finish()
        self._stream.close()
        self._writer = None

    # ------------------------------------------------------------------ writing
    def add_topic(self, info: TopicInfo) -> None:
        """LookupError for a type whose definition is not installed, before anything is
        kept (a topic kept without one would fail again at the next file's start)."""
        if info.name in self.topics:
            return
        if info.definition is None:
            info = replace(info, definition=full_definition(info.type))
        self._register(info)
        self.topics[info.name] = info
        self.counts[info.name] = 0

    def write(self, topic: str, data: bytes, log_time_ns: int) -> None:
        cur = self.files[-1]
        log_time_ns = max(int(log_time_ns), self._last_log)
        roll = (self.max_bytes and self._stream.tell() >= self.max_bytes) or (
            self.max_duration
            and cur.start_ns is not None
            and log_time_ns - cur.start_ns >= self.max_duration
        )
        if roll and cur.count:
            self._close_file()
            self._open_file()
            cur = self.files[-1]
        self._writer.add_message(
            channel_id=self._channels[topic],
            log_time=log_time_ns,
            publish_time=log_time_ns,
            data=data,
        )
        self._last_log = log_time_ns
        cur.start_ns = log_time_ns if cur.start_ns is None else cur.start_ns
        cur.end_ns = log_time_ns
        cur.count += 1
        self.counts[topic] += 1

    def flush(self) -> None:
        """Close the open chunk and push it to the file: readable even after a SIGKILL."""
        if self._writer is not None:
            self._writer.flush()

    @staticmethod
    def failure(e: OSError) -> str:
        """What a write error means for a bag: 'disk full' or 'cannot write'."""
        return "disk full" if e.errno == errno.ENOSPC else "cannot write"

    def abandon(self) -> None:
        """Give up the open file as it stands (e.g. the disk is full): no footer, no
        metadata; what was flushed stays readable. Errors closing it are ignored."""
        stream, self._stream, self._writer = self._stream, None, None
        if stream is not None:
            try:
                stream.close()
            except OSError:
                pass

    def close(self) -> Path:
        if self._writer is not None:
            self._close_file()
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
