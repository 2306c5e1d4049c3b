"""Bag tools: ``python -m hopper_sim.recording.bag info BAG``, ``python -m hopper_sim.recording.bag
recover BAG [--out DIR]`` and ``python -m hopper_sim.recording.bag check RUN_OR_CAMPAIGN_DIR``
(recorded against published message counts of finished trials: zero lost expected).

``recover`` reads what a killed recorder left (every chunk it flushed, at most
``flush_period_s`` old when it died) and writes a complete bag: MCAP with footer and
summary, and metadata.yaml with the right counts. Schemas, QoS and type hashes are taken
from the damaged file itself, not from the installed packages.
"""

from __future__ import annotations

import argparse
import shutil
import sys
from collections import Counter
from pathlib import Path

import yaml

from hopper_sim.common import contract
from hopper_sim.common.cli import OneLineParser
from hopper_sim.common.contract import ExitCode
from hopper_sim.recording.bag_reader import BagError, ReadReport, bag_files, read_bag
from hopper_sim.recording.bag_writer import BagWriter, TopicInfo


def recover(src: str | Path, dst: str | Path) -> ReadReport:
    """Rewrite what is readable of ``src`` as a complete bag ``dst`` (the run's custom data
    comes along, from the record at the start of each file). On a write error (a full
    disk) nothing of ``dst`` is left behind, so a retry elsewhere or later is not blocked."""
    report = ReadReport()
    writer = None
    dst = Path(dst)
    existed = dst.exists()
    try:
        for m in read_bag(src, report):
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
    except OSError as e:
        if writer is not None:
            writer.abandon()
        _remove_partial(dst, existed)
        msg = (
            f"{BagWriter.failure(e)} while recovering into {dst}: {e.strerror}; nothing left there"
        )
        raise BagError(msg) from None
    if writer is None:
        raise BagError(f"{src}: no readable message to recover ({report.describe()})")
    return report


def _remove_partial(dst: Path, existed: bool) -> None:
    """Remove what a failed recover wrote: the directory if it made it, else its files."""
    if not existed:
        shutil.rmtree(dst, ignore_errors=True)
        return
    for f in [*dst.glob("*.mcap"), dst / "metadata.yaml"]:
        f.unlink(missing_ok=True)


def info(path: str | Path) -> tuple[ReadReport, Counter]:
    report, counts, _extent = _scan(path)
    return report, counts


def _scan(path: str | Path) -> tuple[ReadReport, Counter, dict]:
    """Counts per (topic, type), the first and last log time (ns) and each topic's QoS."""
    report = ReadReport()
    counts: Counter = Counter()
    extent: dict = {"start_ns": None, "end_ns": None, "qos": {}}
    for m in read_bag(path, report):
        counts[(m.topic.name, m.topic.type)] += 1
        if extent["start_ns"] is None:
            extent["start_ns"] = m.log_time_ns
        extent["end_ns"] = m.log_time_ns
        if m.topic.name not in extent["qos"]:  # parsed once per topic, not per message
            extent["qos"][m.topic.name] = _qos_words(m.topic.offered_qos_profiles)
    return report, counts, extent


def _qos_words(offered: str) -> str:
    """'reliable, transient_local' from a rosbag2 offered_qos_profiles YAML (the first
    publisher's; depth is not part of what a publisher offers)."""
    try:
        q = (yaml.safe_load(offered) or [{}])[0]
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


def check(run_dir: str | Path) -> tuple[str, dict[str, tuple[int, int]]]:
    """Recorded against published counts of a finished lockstep trial's run directory
    (the simulator's parameters are read from ``run_dir/params``): ('ok' | 'lost' |
    'extra' | 'skipped: why', {topic: (expected, recorded)}). 'lost': a topic has fewer
    messages than the trial published; 'extra': none lost, but a topic has more (a
    stranger publishing on it, or duplicates)."""
    run_dir = Path(run_dir)
    sim_file = f"{contract.SIM_NODE}.yaml"
    try:
        raw = yaml.safe_load((run_dir / "params" / sim_file).read_bytes().decode())
        sim = dict(raw[contract.SIM_NODE]["ros__parameters"])
    except (OSError, ValueError, KeyError, TypeError, yaml.YAMLError):  # ValueError: not UTF-8
        return f"skipped: no params/{sim_file} (not a run_demo run directory)", {}
    report, counts = info(run_dir)
    by_topic = Counter({t: n for (t, _typ), n in counts.items()})
    if (
        sim.get("mode") != contract.Mode.LOCKSTEP.value
        or not report.complete
        or not by_topic[contract.TRIAL_STATUS]
    ):
        return "skipped: not a complete lockstep bag", {}
    want = contract.expected_counts(
        sim["duration_s"],
        sim["control_dt_s"],
        sim["tip_rate_hz"],
        sim["marker_rate_hz"],
        sim.get("state_rate_hz", 0.0),
    )
    rows = {t: (n, by_topic.get(t, 0)) for t, n in want.items()}
    ended_early = by_topic[contract.GOAL_DISTANCE] < want[contract.GOAL_DISTANCE]
    if ended_early:  # unstable or stopped: the trial itself published less
        return "skipped: the trial ended before its duration", rows
    return verdict(rows), rows


def verdict(rows: dict[str, tuple[int, int]]) -> str:
    """'lost' if a topic has fewer messages than published, else 'extra' if one has more,
    else 'ok' (rows: topic -> (expected, recorded))."""
    if any(got < n for n, got in rows.values()):
        return "lost"
    return "extra" if any(got > n for n, got in rows.values()) else "ok"


# ---------------------------------------------------------------------- the verbs
PROG = "hopper-bag"


def info_verb(bag: Path) -> int:
    """Print topics, types, counts and whether the bag is complete: exit 0 complete, 1
    readable but damaged (``recover`` it), 2 nothing readable."""
    report, counts, extent = _scan(bag)
    if not counts and not report.complete:
        raise BagError(f"{bag}: no readable message ({report.describe()})")
    files = bag_files(bag)
    start, end = extent["start_ns"] * 1e-9, extent["end_ns"] * 1e-9
    print(f"Files:             {', '.join(f.name for f in files)}")
    print(f"Bag size:          {sum(f.stat().st_size for f in files) / 2**20:.2f} MiB")
    print("Storage id:        mcap")
    print(f"Duration:          {end - start:.3f} s")
    print(f"Start:             {start:.3f} s (log time: sim time)")
    print(f"End:               {end:.3f} s")
    print(f"Messages:          {sum(counts.values())}")
    print(f"Chunk compression: {_chunk_compression(files)}")
    print("Topics:")
    for (topic, typ), n in sorted(counts.items()):
        print(f"{n:9d}  {topic}  [{typ}]  {extent['qos'][topic]}")
    print(report.describe())
    return ExitCode.OK if report.complete else ExitCode.FAILURE


def check_verb(path: Path) -> int:
    """Recorded vs published counts of one run directory or of every run in a campaign."""
    if not path.is_dir():
        raise BagError(f"{path}: not a run directory or a campaign directory")
    runs = (
        [path]
        if (path / "params").is_dir()
        else sorted(p for p in path.iterdir() if (p / "params").is_dir())
    )
    totals = Counter()
    for run in runs:
        verdict, rows = check(run)
        totals[verdict.split(":")[0]] += 1
        lost = {t: n - got for t, (n, got) in rows.items() if got < n}
        extra = {t: got - n for t, (n, got) in rows.items() if got > n}
        detail = (f" lost {lost}" if lost else "") + (f" extra {extra}" if extra else "")
        print(f"{run.name}: {verdict}{detail}")
    print(", ".join(f"{n} {k}" for k, n in sorted(totals.items())))
    return ExitCode.FAILURE if totals["lost"] or totals["extra"] else ExitCode.OK


def recover_verb(bag: Path, out: Path | None) -> int:
    """Rewrite a damaged bag as a complete one (default output BAG_recovered)."""
    out = out or bag.with_name(bag.name.removesuffix(".mcap") + "_recovered")
    report = recover(bag, out)
    print(f"recovered {report.messages} messages into {out} (source: {report.describe()})")
    return ExitCode.OK


def parser() -> argparse.ArgumentParser:
    ap = OneLineParser(prog=PROG, description="Inspect, check and recover bags.")
    sub = ap.add_subparsers(dest="verb", required=True)
    p = sub.add_parser("info", help="topics, counts and whether the bag is complete")
    p.add_argument("bag", type=Path)
    p.set_defaults(run=lambda a: info_verb(a.bag))
    p = sub.add_parser(
        "check", help="recorded vs published counts of finished trials (a run dir or a campaign)"
    )
    p.add_argument("bag", type=Path)
    p.set_defaults(run=lambda a: check_verb(a.bag))
    p = sub.add_parser("recover", help="rewrite a damaged bag as a complete one")
    p.add_argument("bag", type=Path)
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


if __name__ == "__main__":
    sys.exit(main())
