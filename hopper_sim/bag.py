"""Bag tools: ``python -m hopper_sim.bag info BAG``, ``python -m hopper_sim.bag
recover BAG [--out DIR]`` and ``python -m hopper_sim.bag check RUN_OR_CAMPAIGN_DIR``
(recorded against published message counts of finished trials: zero lost expected).

``recover`` reads what a killed recorder left (every chunk it flushed, at most
``flush_period_s`` old when it died) and writes a complete bag: MCAP with footer and
summary, and metadata.yaml with the right counts. Schemas, QoS and type hashes are taken
from the damaged file itself, not from the installed packages.
"""

from __future__ import annotations

import argparse
import sys
from collections import Counter
from pathlib import Path

import yaml

from hopper_sim.bag_reader import BagError, ReadReport, read_bag
from hopper_sim.bag_writer import BagWriter, TopicInfo


def recover(src: str | Path, dst: str | Path) -> ReadReport:
    report = ReadReport()
    writer = None
    try:
        for m in read_bag(src, report):
            if writer is None:
                writer = BagWriter(dst, custom_data=report.custom_data)
            t = m.topic
            if t.name not in writer.topics:
                qos = yaml.safe_load(t.offered_qos_profiles) if t.offered_qos_profiles else []
                writer.add_topic(TopicInfo(t.name, t.type, qos or [], t.type_hash, t.definition))
            writer.write(t.name, m.data, m.log_time_ns)
    finally:
        if writer is not None:
            writer.close()
    if writer is None:
        raise BagError(f"{src}: no readable message to recover ({report.describe()})")
    return report


def info(path: str | Path) -> tuple[ReadReport, Counter]:
    report = ReadReport()
    counts: Counter = Counter()
    for m in read_bag(path, report):
        counts[(m.topic.name, m.topic.type)] += 1
    return report, counts


def check(run_dir: str | Path) -> tuple[str, dict[str, tuple[int, int]]]:
    """Recorded against published counts of a finished lockstep trial's run directory
    (the simulator's parameters are read from ``run_dir/params``): ('ok' | 'lost' |
    'skipped: why', {topic: (expected, recorded)})."""
    from hopper_sim.topics import GOAL_DISTANCE, TRIAL_STATUS, expected_counts

    run_dir = Path(run_dir)
    try:
        raw = yaml.safe_load((run_dir / "params" / "hopper_sim.yaml").read_text())
        sim = raw["hopper_sim"]["ros__parameters"]
    except (OSError, KeyError, TypeError, yaml.YAMLError):
        return "skipped: no params/hopper_sim.yaml (not a run_demo run directory)", {}
    report, counts = info(run_dir)
    by_topic = Counter({t: n for (t, _typ), n in counts.items()})
    if sim.get("mode") != "lockstep" or not report.complete or not by_topic[TRIAL_STATUS]:
        return "skipped: not a complete lockstep bag", {}
    want = expected_counts(
        sim["duration_s"], sim["control_dt_s"], sim["tip_rate_hz"], sim["marker_rate_hz"]
    )
    rows = {t: (n, by_topic.get(t, 0)) for t, n in want.items()}
    ended_early = by_topic[GOAL_DISTANCE] < want[GOAL_DISTANCE]
    if ended_early:  # unstable or stopped: the trial itself published less
        return "skipped: the trial ended before its duration", rows
    return ("ok" if all(got == n for n, got in rows.values()) else "lost"), rows


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    sub = ap.add_subparsers(dest="cmd", required=True)
    p_info = sub.add_parser("info", help="topics, counts and whether the bag is complete")
    p_info.add_argument("bag", type=Path)
    p_chk = sub.add_parser(
        "check", help="recorded vs published counts of finished trials (a run dir or a campaign)"
    )
    p_chk.add_argument("bag", type=Path)
    p_rec = sub.add_parser("recover", help="rewrite a damaged bag as a complete one")
    p_rec.add_argument("bag", type=Path)
    p_rec.add_argument("--out", type=Path, help="output bag directory (default BAG_recovered)")
    args = ap.parse_args(argv)
    try:
        if args.cmd == "info":
            report, counts = info(args.bag)
            for (topic, typ), n in sorted(counts.items()):
                print(f"{n:8d}  {topic}  [{typ}]")
            print(report.describe())
            return 0 if report.complete else 1
        if args.cmd == "check":
            return _check_cli(args.bag)
        out = args.out or args.bag.with_name(args.bag.name.removesuffix(".mcap") + "_recovered")
        report = recover(args.bag, out)
        print(f"recovered {report.messages} messages into {out} (source: {report.describe()})")
        return 0
    except (BagError, FileExistsError) as e:
        print(f"hopper_sim.bag: {e}", file=sys.stderr)
        return 2


def _check_cli(path: Path) -> int:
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
        print(f"{run.name}: {verdict}" + (f" {lost}" if verdict == "lost" else ""))
    print(", ".join(f"{n} {k}" for k, n in sorted(totals.items())))
    return 1 if totals["lost"] else 0


if __name__ == "__main__":
    sys.exit(main())
