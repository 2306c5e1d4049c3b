"""A rosbag2 bag directory (no rclpy): its MCAP files, in the order metadata.yaml lists
them or by their split index, and its ``metadata.yaml``, read (``load_metadata``) and
held against what a reader found in the MCAP files (``check_metadata``).

rosbag2 opens a bag from metadata.yaml alone (``ros2 bag info``/``play``; a bag without a
usable one needs ``ros2 bag reindex``), so the messages read from the MCAP files promise
nothing about it: a damaged metadata.yaml (not UTF-8, not YAML, another shape) never
stops a bag from being read, and ``check_metadata`` says what is wrong with it.
"""

from __future__ import annotations

from collections import Counter
from pathlib import Path

import yaml

METADATA_FILE = "metadata.yaml"


class BagError(Exception):
    """The bag cannot be read (or, with strict=True, is not complete)."""


class MetadataError(Exception):
    """What makes a bag directory's metadata.yaml unusable or untrue (the message says)."""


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
        names = load_metadata(bag_dir)["relative_file_paths"]
    except MetadataError:
        return []
    files = [bag_dir / n for n in names if isinstance(n, str) and Path(n).name == n]
    if files and len(files) == len(names) and all(f.is_file() for f in files):
        return files
    return []


# The keys of rosbag2_bagfile_information a reader opening the bag needs, and their types
METADATA_KEYS = {
    "storage_identifier": str,
    "relative_file_paths": list,
    "message_count": int,
    "topics_with_message_count": list,
}


def load_yaml(text: str):
    """``yaml.safe_load(text)``, parsed by libyaml where PyYAML has it: the same values
    (the same constructor), ~10x faster; a bag's metadata.yaml and QoS were most of a
    short bag's check. A document libyaml refuses is parsed again by PyYAML's own
    parser, so an error says what it always said."""
    loader = getattr(yaml, "CSafeLoader", None)
    if loader is not None:
        try:
            return yaml.load(text, Loader=loader)  # the safe constructor, C parser
        except yaml.YAMLError:
            pass
    return yaml.safe_load(text)


def load_metadata(bag_dir: Path) -> dict:
    """The ``rosbag2_bagfile_information`` of ``bag_dir/metadata.yaml``; MetadataError
    when it is missing, not UTF-8 YAML, or lacks what rosbag2 opens a bag with."""
    try:
        doc = load_yaml((bag_dir / METADATA_FILE).read_bytes().decode())
    except FileNotFoundError:
        raise MetadataError("missing") from None
    except OSError as e:
        raise MetadataError(f"cannot read: {e.strerror}") from None
    except UnicodeDecodeError:
        raise MetadataError("not UTF-8 text") from None
    except (yaml.YAMLError, ValueError, RecursionError) as e:
        # ValueError: a YAML timestamp out of range
        raise MetadataError(f"not YAML ({_yaml_error(e)})") from None
    if not isinstance(doc, dict):
        raise MetadataError(f"not a mapping but {type(doc).__name__}")
    info = doc.get("rosbag2_bagfile_information")
    if not isinstance(info, dict):
        raise MetadataError("no rosbag2_bagfile_information mapping")
    for key, kind in METADATA_KEYS.items():
        value = info.get(key)
        if not isinstance(value, kind) or isinstance(value, bool):
            raise MetadataError(f"no {key} ({kind.__name__})")
    return info


def _yaml_error(e: Exception) -> str:
    """A YAML error in one line: where and what."""
    mark, problem = getattr(e, "problem_mark", None), getattr(e, "problem", None)
    if mark is not None and problem:
        return f"line {mark.line + 1}: {problem}"
    return " ".join(str(e).split())[:100] or type(e).__name__


def check_metadata(bag_dir: Path, report) -> str:
    """What is wrong with ``bag_dir``'s metadata.yaml, as "<path>: what", or "": it must
    be usable (``load_metadata``) and agree with the MCAP files as ``report`` (a
    ``bag_reader.ReadReport``) read them whole: the same file list, message count, and
    count of each topic and file (a topic without messages may be listed, with 0: the
    writer lists every topic it took)."""
    try:
        info = load_metadata(bag_dir)
        present = [f.name for f in sorted(bag_dir.glob("*.mcap"), key=_split_index)]
        if info["relative_file_paths"] != present:
            listed = info["relative_file_paths"]
            raise MetadataError(f"relative_file_paths lists {listed}, the bag holds {present}")
        if info["message_count"] != report.messages:
            raise MetadataError(
                f"message_count is {info['message_count']}, the MCAP files hold {report.messages}"
            )
        topics = _listed_counts(info, "topics_with_message_count", ("topic_metadata", "name"))
        _same_counts("topics_with_message_count", topics, report.topic_counts)
        if "files" in info:  # per file, since rosbag2's version 5
            _same_counts("files", _listed_counts(info, "files", ("path",)), report.file_counts)
    except MetadataError as e:
        return f"{bag_dir / METADATA_FILE}: {e}"
    return ""


def _same_counts(key: str, listed: dict[str, int], found: Counter) -> None:
    """MetadataError at the first name whose listed count is not the count found."""
    for name in sorted(set(listed) | set(found)):
        if name not in listed:
            raise MetadataError(f"{key} lacks {name}, of {found[name]} messages")
        if listed[name] != found.get(name, 0):
            raise MetadataError(
                f"{key} gives {name} {listed[name]} messages, the MCAP files hold "
                f"{found.get(name, 0)}"
            )


def _listed_counts(info: dict, key: str, name_at: tuple[str, ...]) -> dict:
    """{name: message_count} of a list of mappings of ``info`` (``name_at``: the keys of
    an entry's name); MetadataError for an entry of another shape."""
    entries = info.get(key)
    counts = {}
    for entry in entries if isinstance(entries, list) else [None]:
        name = entry
        for k in name_at:
            name = name.get(k) if isinstance(name, dict) else None
        n = entry.get("message_count") if isinstance(entry, dict) else None
        if not isinstance(name, str) or not isinstance(n, int) or isinstance(n, bool):
            raise MetadataError(f"{key}: an entry without {'.'.join(name_at)} and message_count")
        counts[name] = n
    return counts


def _split_index(f: Path) -> tuple[int, str]:
    stem = f.stem.rsplit("_", 1)
    return (int(stem[1]) if len(stem) == 2 and stem[1].isdigit() else 0, f.name)
