"""Bag tools: ``python -m hopper_sim.recording.bag info BAG``, ``python -m hopper_sim.recording.bag
recover BAG [--out DIR]`` and ``python -m hopper_sim.recording.bag check RUN_OR_CAMPAIGN_DIR
[--skip-unverifiable]`` (recorded against published message counts of finished trials,
zero lost expected, log times against sim stamps, and the bag's metadata.yaml against its
MCAP files; ``check`` returns a ``CheckResult``, exit 0 only when every run was checked
and is ok).

``recover`` reads what a killed recorder left (every chunk it flushed, at most
``flush_period_s`` old when it died) and writes a complete bag: MCAP with footer and
summary, and metadata.yaml with the right counts. Schemas, QoS and type hashes are taken
from the damaged file itself, not from the installed packages. A bag whose metadata.yaml
is damaged or untrue (``bag_reader.check_metadata``) is recovered the same way, as
``ros2 bag reindex`` would: its metadata.yaml written anew from the MCAP files.
"""

from __future__ import annotations

import argparse
import enum
import os
import shutil
import sys
from collections import Counter
from dataclasses import dataclass, field
from pathlib import Path

import yaml

from hopper_sim.common import contract
from hopper_sim.common.cli import OneLineParser
from hopper_sim.common.contract import ExitCode
from hopper_sim.recording.bag_reader import (
    BagError,
    MetadataError,
    ReadReport,
    bag_files,
    load_metadata,
    load_yaml,
    read_bag,
    tally_bag,
)
from hopper_sim.recording.bag_writer import BagWriter, TopicInfo

PROG = "hopper-bag"
RUN_PARAMS = "params"  # a run directory's parameter files, which ``check`` reads


def recover(src: str | Path, dst: str | Path, progress: bool = False) -> ReadReport:
    """Rewrite what is readable of ``src`` as a complete bag ``dst`` (the run's custom data
    comes along, from the record at the start of each file, and a run directory's params/).
    On a write error (a full disk) nothing of ``dst`` is left behind, so a retry elsewhere
    or later is not blocked. ``progress``: a bar of the messages written on stderr, when
    that is a terminal."""
    report = ReadReport()
    writer = None
    dst = Path(dst)
    existed, had_params = dst.exists(), (dst / RUN_PARAMS).exists()
    try:
        for m in _counted(read_bag(src, report), progress):
            if writer is None:
                writer = BagWriter(dst, custom_data=report.custom_data)
            t = m.topic
            if t.name not in writer.topics:
                writer.add_topic(
                    TopicInfo(t.name, t.type, t.offered_qos, t.type_hash, t.definition)
                )
            writer.write(t.name, m.data, m.log_time_ns)
        if writer is not None:
            writer.close()
            _copy_params(Path(src), dst)
    except OSError as e:
        if writer is not None:
            writer.abandon()
        _remove_partial(dst, existed, had_params)
        msg = (
            f"{BagWriter.failure(e)} while recovering into {dst}: {e.strerror}; nothing left there"
        )
        raise BagError(msg) from None
    if writer is None:
        raise BagError(f"{src}: no readable message to recover ({report.describe()})")
    return report


def _counted(messages, progress: bool, every: int = 1000):
    """``messages`` as they are, counted on a tqdm bar (``every`` at a time: a bar's
    update a message would cost more than the message; a 250 s trial's 96,262 messages
    recover in ~1 s) where ``progress`` and stderr is a terminal (tqdm's disable=None)."""
    from tqdm import tqdm

    with tqdm(
        desc="recover", unit="msg", unit_scale=True, disable=None if progress else True
    ) as bar:
        n = 0
        for m in messages:
            yield m
            n += 1
            if n % every == 0:
                bar.update(every)
        bar.update(n % every)


def _copy_params(src: Path, dst: Path) -> None:
    """A run directory's params/ into the recovered bag (unless it has one), so that the
    recovered run is one ``check`` can verify: its verdict needs the trial's parameters."""
    if (src / RUN_PARAMS).is_dir() and not (dst / RUN_PARAMS).exists():
        shutil.copytree(src / RUN_PARAMS, dst / RUN_PARAMS)


def _remove_partial(dst: Path, existed: bool, had_params: bool) -> None:
    """Remove what a failed recover wrote: the directory if it made it, else its files
    (and params/, unless it was there before)."""
    if not existed:
        shutil.rmtree(dst, ignore_errors=True)
        return
    for f in [*dst.glob("*.mcap"), dst / "metadata.yaml"]:
        f.unlink(missing_ok=True)
    if not had_params:
        shutil.rmtree(dst / RUN_PARAMS, ignore_errors=True)


def info(path: str | Path) -> tuple[ReadReport, Counter]:
    report, counts, _extent = _scan(path)
    return report, counts


# The topics whose log time must follow their sim stamp (the header's, /clock's value).
STAMPED = (contract.CLOCK, contract.GOAL_DISTANCE)


def _scan(path: str | Path) -> tuple[ReadReport, Counter, dict]:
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


class Verdict(enum.Enum):
    """What ``check`` found of a run. Verified: ok, lost (a topic has fewer messages than
    the trial published), extra (none lost, one has more: a stranger on the topic, or
    duplicates), clock (the log times left the messages' sim stamps), bad metadata (the
    MCAP files were read whole, but metadata.yaml, from which rosbag2 opens the bag, is
    unreadable or disagrees with them: a failure, never skipped, as ``recover`` mends it
    with nothing lost). Not verifiable: the rest, the result's reason says why."""

    OK = "ok"
    LOST = "lost"
    EXTRA = "extra"
    CLOCK = "clock"
    BAD_METADATA = "bad metadata"
    INCOMPLETE = "incomplete"  # the bag is truncated, damaged or missing
    ENDED_EARLY = "ended early"  # unstable or stopped: the trial itself published less
    NOT_LOCKSTEP = "not lockstep"  # a real-time trial: its counts are not fixed
    NOT_A_RUN = "not a run"  # no simulator parameter file: not a run_demo run directory

    @property
    def verified(self) -> bool:
        """Whether the run's bag was checked against its trial (ok or not)."""
        return self in (
            Verdict.OK,
            Verdict.LOST,
            Verdict.EXTRA,
            Verdict.CLOCK,
            Verdict.BAD_METADATA,
        )

    @property
    def failed(self) -> bool:
        """Checked and not ok."""
        return self.verified and self is not Verdict.OK

    @property
    def read_whole(self) -> bool:
        """Whether the check read every MCAP file of the bag to its end and held its
        metadata.yaml to them (ok, lost, extra, clock or ended early): an analysis of
        the bag reads it complete, without a warning."""
        return self in (Verdict.OK, Verdict.LOST, Verdict.EXTRA, Verdict.CLOCK, Verdict.ENDED_EARLY)


@dataclass(frozen=True)
class CheckResult:
    """``check``'s answer: the verdict, why (for the verdicts that need one) and the
    counts, {topic: (published, recorded)} (empty where they could not be taken)."""

    verdict: Verdict
    reason: str = ""
    rows: dict[str, tuple[int, int]] = field(default_factory=dict)

    def __str__(self) -> str:
        return self.verdict.value + (f": {self.reason}" if self.reason else "")


# How far a log time may be from its message's sim stamp. The recorder logs at its own
# sim clock, which its time source moves on the /clock it takes: behind the messages
# while that subscription waits for the recorder's draining of the others, ahead while
# the recorder works through a backlog. Measured over a 250 s trial as processes (10,002
# stamped messages): -3.15 .. +1.95 s, 340 beyond 1 s; composed: 0 (one /clock path).
# A recorder switched to the wall clock is ~1.8e9 s away.
CLOCK_TOLERANCE_S = 30.0


def check(run_dir: str | Path) -> CheckResult:
    """Recorded against published counts of a finished lockstep trial's run directory
    (the simulator's parameters are read from ``run_dir/params``), the log times against
    the sim stamps, and its metadata.yaml against its MCAP files (``check_metadata``)."""
    run_dir = Path(run_dir)
    sim_file = f"{contract.SIM_NODE}.yaml"
    try:
        raw = load_yaml((run_dir / RUN_PARAMS / sim_file).read_bytes().decode())
        sim = dict(raw[contract.SIM_NODE]["ros__parameters"])
    except (OSError, ValueError, KeyError, TypeError, yaml.YAMLError):  # ValueError: not UTF-8
        return CheckResult(Verdict.NOT_A_RUN, f"no readable {RUN_PARAMS}/{sim_file}")
    if sim.get("mode") != contract.Mode.LOCKSTEP.value:
        return CheckResult(Verdict.NOT_LOCKSTEP, "a real-time trial: its counts are not fixed")
    try:
        report, counts, extent = _scan(run_dir)
    except BagError as e:
        return CheckResult(Verdict.INCOMPLETE, str(e))
    by_topic = Counter({t: n for (t, _typ), n in counts.items()})
    if not report.complete:
        return CheckResult(Verdict.INCOMPLETE, report.describe())
    if report.metadata:  # what ros2 bag info/play would open the bag from
        mend = f"{PROG} recover {run_dir} writes one from the MCAP files"
        return CheckResult(Verdict.BAD_METADATA, f"{report.metadata}; {mend}")
    if not by_topic[contract.TRIAL_STATUS]:
        return CheckResult(Verdict.INCOMPLETE, f"no {contract.TRIAL_STATUS} recorded")
    off = extent["clock_off"]
    if off is not None and off[0] > CLOCK_TOLERANCE_S * 1e9:
        _, topic, stamp, logged = off
        return CheckResult(
            Verdict.CLOCK,
            f"a {topic} message stamped {stamp * 1e-9:.3f} s was logged at "
            f"{logged * 1e-9:.3f} s (more than {CLOCK_TOLERANCE_S} s apart: the "
            "recorder's clock left the sim time)",
        )
    want = contract.expected_counts(
        sim["duration_s"],
        sim["control_dt_s"],
        sim["tip_rate_hz"],
        sim["marker_rate_hz"],
        sim.get("state_rate_hz", 0.0),
    )
    rows = {t: (n, by_topic.get(t, 0)) for t, n in want.items()}
    if by_topic[contract.GOAL_DISTANCE] < want[contract.GOAL_DISTANCE]:
        return CheckResult(Verdict.ENDED_EARLY, "the trial ended before its duration", rows)
    return CheckResult(verdict(rows), "", rows)


def verdict(rows: dict[str, tuple[int, int]]) -> Verdict:
    """LOST if a topic has fewer messages than published, else EXTRA if one has more,
    else OK (rows: topic -> (expected, recorded))."""
    if any(got < n for n, got in rows.values()):
        return Verdict.LOST
    return Verdict.EXTRA if any(got > n for n, got in rows.values()) else Verdict.OK


# ---------------------------------------------------------------------- the verbs


def info_verb(bag: Path, topic_names: bool = False) -> int:
    """Print the bag as ``ros2 bag info`` does (Jazzy's fields and layout: ``Files:``,
    ``Bag size:``, ..., ``Topic information: Topic: T | Type: ... | Count: N |
    Serialization Format: cdr``, ``Service:``), then the project's own lines: the chunk
    compression, each topic's offered QoS and whether the bag is complete.
    ``topic_names``: the topic names alone, one a line (``ros2 bag info -t``). Exit 0
    complete, 1 readable but damaged (``recover`` it: a partial MCAP file, or a
    metadata.yaml that is damaged or untrue, one warning line on stderr), 2 nothing
    readable."""
    report, counts, extent = _scan(bag)
    if not counts and not report.complete:
        raise BagError(f"{bag}: no readable message ({report.describe()})")
    if report.metadata:
        print(f"{PROG}: warning: {report.metadata_warning()}", file=sys.stderr)
    topics = _topic_rows(bag, counts)
    if topic_names:
        print("\n".join(name for name, _type, _n in topics))
    else:
        files = bag_files(bag)
        print(rosbag2_info(files, _bag_size(bag), extent, topics, _distro(bag)), end="")
        _print_extras(files, extent, topics, report)
    return ExitCode.OK if report.complete and not report.metadata else ExitCode.FAILURE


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


def _print_extras(files, extent: dict, topics, report: ReadReport) -> None:
    """The project's lines under rosbag2's: what ``ros2 bag info`` does not say."""
    qos = [f"{n}: {extent['qos'].get(n, '-')}" for n, _t, _c in topics]
    print()
    print("Log time:          sim time (the recorder runs with use_sim_time)")
    print(f"Chunk compression: {_chunk_compression(files)}")
    print("Offered QoS:       " + f"\n{INDENT}".join(qos))
    print(f"Read:              {report.describe()}")


def check_verb(path: Path, skip_unverifiable: bool = False) -> int:
    """Check one run directory or every run of a campaign: one line a run, then the
    totals. Exit 0 when every run is ok, 1 when one is not or could not be checked
    (incomplete, damaged, real time, ended early, not a run: its line says which), unless
    ``skip_unverifiable``: those are counted as skipped. 2 (BagError): not a run or a
    campaign directory at all."""
    if not path.is_dir():
        raise BagError(f"{path}: not a run directory or a campaign directory")
    runs = (
        [path]
        if (path / RUN_PARAMS).is_dir()
        else sorted(p for p in path.iterdir() if (p / RUN_PARAMS).is_dir())
    )
    if not runs:
        raise BagError(f"{path}: no run here (neither params/ nor a run directory holding one)")
    totals = Counter()
    for run in runs:
        result = check(run)
        skipped = skip_unverifiable and not result.verdict.verified
        totals["skipped" if skipped else result.verdict.value] += 1
        rows = result.rows
        lost = {t: n - got for t, (n, got) in rows.items() if got < n}
        extra = {t: got - n for t, (n, got) in rows.items() if got > n}
        detail = (f" lost {lost}" if lost else "") + (f" extra {extra}" if extra else "")
        print(f"{run.name}: {'skipped: ' if skipped else ''}{result}{detail}")
    print(", ".join(f"{n} {k}" for k, n in sorted(totals.items())))
    return ExitCode.OK if set(totals) <= {Verdict.OK.value, "skipped"} else ExitCode.FAILURE


def recover_verb(bag: Path, out: Path | None) -> int:
    """Rewrite a damaged bag as a complete one (default output BAG_recovered)."""
    out = out or bag.with_name(bag.name.removesuffix(".mcap") + "_recovered")
    report = recover(bag, out, progress=True)
    source = report.describe() + (f"; {report.metadata}" if report.metadata else "")
    print(f"recovered {report.messages} messages into {out} (source: {source})")
    return ExitCode.OK


def parser() -> argparse.ArgumentParser:
    ap = OneLineParser(prog=PROG, description="Inspect, check and recover bags.")
    sub = ap.add_subparsers(dest="verb", required=True)
    p = sub.add_parser(
        "info",
        help="the bag as ros2 bag info prints it, then whether it is complete",
    )
    p.add_argument("bag", type=Path, help="a run directory (its metadata.yaml and .mcap files)")
    p.add_argument(
        "-t", "--topic-name", action="store_true", help="only the topic names, one a line"
    )
    p.set_defaults(run=lambda a: info_verb(a.bag, a.topic_name))
    p = sub.add_parser(
        "check",
        help="recorded vs published counts of finished trials (a run dir or a campaign)",
    )
    p.add_argument("bag", type=Path, help="a run directory, or a campaign's directory of runs")
    p.add_argument(
        "--skip-unverifiable",
        action="store_true",
        help="count runs that cannot be checked (incomplete or damaged bag, real time, "
        "ended early, not a run) as skipped, not as a failure",
    )
    p.set_defaults(run=lambda a: check_verb(a.bag, a.skip_unverifiable))
    p = sub.add_parser(
        "recover",
        help="rewrite a damaged bag as a complete one",
    )
    p.add_argument("bag", type=Path, help="a run directory (its metadata.yaml and .mcap files)")
    p.add_argument("--out", type=Path, help="output bag directory (default BAG_recovered)")
    p.set_defaults(run=lambda a: recover_verb(a.bag, a.out))
    return ap


def main(argv=None) -> int:
    args = parser().parse_args(argv)
    try:
        return args.run(args)
    except (BagError, FileExistsError) as e:
        print(f"{PROG}: {e}", file=sys.stderr)
        return ExitCode.USAGE
    except BrokenPipeError:  # `hopper-bag info -t BAG | head`: the reader has had enough
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return ExitCode.OK


if __name__ == "__main__":
    sys.exit(main())
