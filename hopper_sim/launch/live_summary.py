"""A trial's check and summary as its campaign worker ends it (no rclpy): the bag checked
once (``recording.bag_check.check``), the trial read from the bytes its recorder wrote
(``RecorderCore.kept``), not from the bag read back and decoded again; a trial whose
recorder ran in a process of its own (``--composition processes``, on Dask) from those
bytes read back from its bag (``summarise_read_back``), where the trial ran.

Why: after a campaign, the analysis read every bag whole and decoded five topics of it
with the schemas stored in the bag (mcap_ros2's decoders, in Python), one bag after
another in one process, with the campaign's workers idle. The bytes the recorder wrote
are the bag's messages in the bag's order, so feeding their fields (``wire.cdr.reader``,
~1 us a message) to ``analysis.trials.Trial``'s feed gives the trial the bag gives, to
the last bit, and ``summary_row`` the same row (tested against the bag's, every column).
Done in the worker, it runs while the campaign's other worker runs its trial.

A bag the check did not read whole (incomplete, its metadata.yaml untrue, not a lockstep
run) gets no summary here: the campaign's analysis reads it as before, with its warnings.
"""

from __future__ import annotations

import time
from pathlib import Path

from geometry_msgs.msg import PoseStamped

from hopper_interfaces_msgs.msg import AsmState, GoalDistance, RotorCommand, TrialStatus
from hopper_sim.analysis.trials import (
    SUMMARY_TOPICS,
    SUMMARY_VERSION,
    Trial,
    save_series,
    summary_row,
)
from hopper_sim.common import contract
from hopper_sim.recording.bag_check import check
from hopper_sim.recording.bag_reader import ReadReport, read_bag
from hopper_sim.wire.cdr import HEADER_FIELDS, reader

_STAMP = list(HEADER_FIELDS[:2])
_GOAL = [*_STAMP, "distance_m", "goal.x", "goal.y", "bearing_rad"]
_ASM = [*_STAMP, "nearest_attractor", "omega_rad_s", "activity", "attractors_rad_s"]
_POSE = [*_STAMP, "pose.position.x", "pose.position.y", "pose.orientation.z", "pose.orientation.w"]
# topic -> (what its bytes give, in the order of the Trial's feed method; that method)
FEED = {
    contract.GOAL_DISTANCE: (reader(GoalDistance, _GOAL), Trial.on_goal),
    contract.ASM_STATE: (reader(AsmState, _ASM), Trial.on_asm),
    contract.TRIAL_STATUS: (reader(TrialStatus, [*_STAMP, "phase"]), Trial.on_status),
    contract.POSE: (reader(PoseStamped, _POSE), Trial.on_pose),
    contract.ROTOR_COMMAND: (reader(RotorCommand, [*_STAMP, "omega_rad_s"]), Trial.on_command),
}
# What the recorder keeps for it (``composed.Tap.keep``): the topics ``load_trial`` reads
KEEP = SUMMARY_TOPICS
assert set(FEED) == KEEP, "a summary topic without its reader, or a reader too many"


def trial_from_records(bag: Path, records, custom: dict) -> Trial:
    """The trial of ``records`` ((topic, CDR bytes) in the bag's order) as ``load_trial``
    reads it from the bag ``bag``: the same feed, the same values."""
    trial = Trial(Path(bag), ReadReport(), dict(custom))
    for topic, data in records:
        read, feed = FEED[topic]
        feed(trial, *read(data))
    return trial


def summarise(run_dir: Path, records, custom: dict, figure: Path | None, phases: dict) -> dict:
    """Check the bag of ``run_dir`` and, if the check read it whole, the trial's summary
    row (but the bag's path), its custom data and its Fig. 10 series (``save_series``),
    and Fig. 8 into ``figure``; the wall time of each step into ``phases`` (s)."""
    out, whole = checked(run_dir, phases)
    return out | summary(run_dir, records, custom, figure, phases) if whole else out


def summarise_read_back(run_dir: Path, figure: Path | None, phases: dict) -> dict:
    """``summarise`` for a trial whose recorder was not in the process: the summary
    topics and the custom data read back from its bag (the bytes it wrote, in its order;
    ~0.2 s a 250 s bag), after the check."""
    out, whole = checked(run_dir, phases)
    if not whole:
        return out
    report, t0 = ReadReport(), time.monotonic()
    records = [(m.topic.name, m.data) for m in read_bag(run_dir, report) if m.topic.name in KEEP]
    phases["check_s"] += time.monotonic() - t0  # a read of the bag, as the check's
    return out | summary(run_dir, records, report.custom_data, figure, phases)


def checked(run_dir: Path, phases: dict) -> tuple[dict, bool]:
    """The check of ``run_dir``'s bag (its time into ``phases``): its verdict (and why,
    if not ok), and whether it read the bag whole (then a summary can be made)."""
    t0 = time.monotonic()
    result = check(run_dir)
    out: dict = {"bag_check": result.verdict.value}
    if result.verdict.failed or not result.verdict.verified:
        out["bag_check_detail"] = describe_check(result)
    phases["check_s"] = time.monotonic() - t0
    return out, result.verdict.read_whole


def summary(run_dir: Path, records, custom: dict, figure: Path | None, phases: dict) -> dict:
    """The trial of ``records`` (``summarise``'s): its summary row, version and custom
    data; its Fig. 10 series saved, its Fig. 8 drawn into ``figure``."""
    t1 = time.monotonic()
    trial = trial_from_records(run_dir, records, custom)
    row = summary_row(trial)
    del row["bag"]  # the campaign's path to it, which the analysis gives
    save_series(trial, run_dir)
    t2 = time.monotonic()
    phases["summary_s"] = t2 - t1
    if figure is not None:
        from hopper_sim.analysis.figures import fig_trial  # matplotlib: only when drawn

        fig_trial(trial, Path(figure))
        phases["figure_s"] = time.monotonic() - t2
    return {"summary": row, "summary_version": SUMMARY_VERSION, "custom": dict(custom)}


def describe_check(result) -> str:
    """A check's result in a line, with what was lost or extra per topic."""
    off = {t: got - n for t, (n, got) in result.rows.items() if got != n}
    return str(result) + (f" (recorded - published: {off})" if off else "")
