"""Check a recorded trial (no rclpy): its bag's recorded against published message counts
of a finished lockstep trial, zero lost expected, log times against sim stamps, and the
bag's metadata.yaml against its MCAP files (``hopper-bag check``, ``recording/bag.py``).
"""

from __future__ import annotations

import enum
from collections import Counter
from dataclasses import dataclass, field
from pathlib import Path

import yaml

from hopper_sim.common import contract
from hopper_sim.common.run_layout import PARAMS_DIR
from hopper_sim.recording.bag_directory import BagError, load_yaml
from hopper_sim.recording.bag_info import scan

PROG = "hopper-bag"  # the command whose ``recover`` a bad metadata.yaml's verdict names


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
        raw = load_yaml((run_dir / PARAMS_DIR / sim_file).read_bytes().decode())
        sim = dict(raw[contract.SIM_NODE]["ros__parameters"])
    except (OSError, ValueError, KeyError, TypeError, yaml.YAMLError):  # ValueError: not UTF-8
        return CheckResult(Verdict.NOT_A_RUN, f"no readable {PARAMS_DIR}/{sim_file}")
    if sim.get("mode") != contract.Mode.LOCKSTEP.value:
        return CheckResult(Verdict.NOT_LOCKSTEP, "a real-time trial: its counts are not fixed")
    try:
        report, counts, extent = scan(run_dir)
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


def runs_in(path: Path) -> list[Path]:
    """The run directory ``path``, or the run directories of the campaign ``path``.
    BagError: neither."""
    if not path.is_dir():
        raise BagError(f"{path}: not a run directory or a campaign directory")
    runs = (
        [path]
        if (path / PARAMS_DIR).is_dir()
        else sorted(p for p in path.iterdir() if (p / PARAMS_DIR).is_dir())
    )
    if not runs:
        raise BagError(f"{path}: no run here (neither params/ nor a run directory holding one)")
    return runs
