"""Bag tools: ``python -m hopper_sim.recording.bag info BAG``, ``python -m hopper_sim.recording.bag
recover BAG [--out DIR]`` and ``python -m hopper_sim.recording.bag check RUN_OR_CAMPAIGN_DIR
[--skip-unverifiable]`` (recorded against published message counts of finished trials,
zero lost expected, log times against sim stamps, and the bag's metadata.yaml against its
MCAP files; exit 0 only when every run was checked and is ok).

The command line: it parses and calls ``bag_info`` (what a bag holds), ``bag_check`` (a
recorded trial against what it published) and ``bag_recover`` (a complete bag from a
damaged one).
"""

from __future__ import annotations

import argparse
import os
import sys
from collections import Counter
from pathlib import Path

from hopper_sim.common.cli import OneLineParser, input_errors_in_one_line
from hopper_sim.common.contract import ExitCode
from hopper_sim.recording.bag_check import PROG, Verdict, check, runs_in
from hopper_sim.recording.bag_info import info_text
from hopper_sim.recording.bag_reader import BagError
from hopper_sim.recording.bag_recover import recover


def info_verb(bag: Path, topic_names: bool = False) -> int:
    """Print the bag as ``ros2 bag info`` does, then the project's own lines
    (``bag_info.info_text``). Exit 0 complete, 1 readable but damaged (``recover`` it: a
    partial MCAP file, or a metadata.yaml that is damaged or untrue, one warning line on
    stderr), 2 nothing readable."""
    text, report = info_text(bag, topic_names)
    if report.metadata:
        print(f"{PROG}: warning: {report.metadata_warning()}", file=sys.stderr)
    print(text, end="")
    return ExitCode.OK if report.complete and not report.metadata else ExitCode.FAILURE


def check_verb(path: Path, skip_unverifiable: bool = False) -> int:
    """Check one run directory or every run of a campaign: one line a run, then the
    totals. Exit 0 when every run is ok, 1 when one is not or could not be checked
    (incomplete, damaged, real time, ended early, not a run: its line says which), unless
    ``skip_unverifiable``: those are counted as skipped. 2 (BagError): not a run or a
    campaign directory at all."""
    totals = Counter()
    for run in runs_in(path):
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
        return input_errors_in_one_line(PROG, lambda: args.run(args), (BagError, FileExistsError))
    except BrokenPipeError:  # `hopper-bag info -t BAG | head`: the reader has had enough
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return ExitCode.OK


if __name__ == "__main__":
    sys.exit(main())
