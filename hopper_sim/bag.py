"""Bag tools: ``python -m hopper_sim.bag info BAG`` and ``python -m hopper_sim.bag
recover BAG [--out DIR]``.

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


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    sub = ap.add_subparsers(dest="cmd", required=True)
    p_info = sub.add_parser("info", help="topics, counts and whether the bag is complete")
    p_info.add_argument("bag", type=Path)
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
        out = args.out or args.bag.with_name(args.bag.name.removesuffix(".mcap") + "_recovered")
        report = recover(args.bag, out)
        print(f"recovered {report.messages} messages into {out} (source: {report.describe()})")
        return 0
    except (BagError, FileExistsError) as e:
        print(f"hopper_sim.bag: {e}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
