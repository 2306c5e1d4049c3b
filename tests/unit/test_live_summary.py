"""A campaign worker's summary of its trial (``launch.live_summary``, no ROS graph): the
trial read from the bytes its recorder wrote is the trial ``load_trial`` reads from the
bag, field for field, and so is its summary row; the bag is checked once, and one the
check did not read whole gets no summary; what the campaign's analysis then does with
the stored rows; the bench's breakdown of a campaign."""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import pytest
import yaml
from geometry_msgs.msg import PoseStamped

from hopper_interfaces_msgs.msg import AsmState, GoalDistance, RotorCommand, TipState, TrialStatus
from hopper_sim.analysis.campaign_analysis import analyse
from hopper_sim.analysis.trials import SERIES_FILE, load_trial, summary_row
from hopper_sim.bench.sweep import PHASES, breakdown, own_physics
from hopper_sim.common import contract
from hopper_sim.common.contract import Phase
from hopper_sim.launch.live_summary import KEEP, summarise, trial_from_records
from hopper_sim.recording.bag_writer import BagWriter, TopicInfo
from hopper_sim.wire.cdr import encoder

PERIOD_NS = 50_000_000
CUSTOM = {"controller": "asm", "trial": "3", "sigma": "150.0", "seed": "7"}
SIM = {"mode": "lockstep", "duration_s": 2.0, "control_dt_s": 0.05, "tip_rate_hz": 20.0,
       "marker_rate_hz": 0.0, "state_rate_hz": 0.0}  # fmt: skip


def _stamped(msg, ns: int) -> bytes:
    msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(ns, 10**9)
    return encoder(type(msg))(msg)


def _period(k: int, last: int, unstable: bool) -> list[tuple[str, bytes]]:
    """What a trial's topics carry at reading ``k`` (its final status at ``last``)."""
    ns = k * PERIOD_NS
    d = 1.4 - 0.003 * k + 0.01 * math.sin(k)
    g = GoalDistance(distance_m=d, bearing_rad=0.1 * k)
    g.goal.x, g.goal.y = 1.0, 1.0
    pose = PoseStamped()
    pose.pose.position.x, pose.pose.position.y = 0.01 * k, -0.002 * k
    pose.pose.orientation.z, pose.pose.orientation.w = math.sin(0.01 * k), math.cos(0.01 * k)
    asm = AsmState(omega_rad_s=27.5 + (k % 7), activity=0.7, nearest_attractor=(k // 9) % 2,
                   attractors_rad_s=[27.5, 42.5])  # fmt: skip
    end = Phase.UNSTABLE if unstable else Phase.FINISHED
    status = TrialStatus(phase=int(end if k == last else Phase.RUNNING))
    tip = TipState()
    tip.position.z = 0.01 * k
    return [
        (contract.GOAL_DISTANCE, _stamped(g, ns)),
        (contract.POSE, _stamped(pose, ns)),
        (contract.TRIAL_STATUS, _stamped(status, ns)),
        (contract.TIP_STATE, _stamped(tip, ns)),
        (contract.ROTOR_COMMAND, _stamped(RotorCommand(omega_rad_s=asm.omega_rad_s), ns)),
        (contract.ASM_STATE, _stamped(asm, ns)),
    ]


def trial_messages(last: int = 40, unstable: bool = False) -> list[tuple[str, bytes]]:
    """A trial's messages in a recorder's order of arrival, with what the metrics are
    made to cope with: a reading re-sent while the simulator waits, ASM states out of
    stamp order, an answer to the final reading and a pose stamped again."""
    out = [m for k in range(last + 1) for m in _period(k, last, unstable)]
    out.insert(30, out[0])  # the first reading re-sent
    i = next(i for i, (t, _) in enumerate(out) if t == contract.ASM_STATE)
    j = next(j for j, (t, _) in enumerate(out) if j > i and t == contract.ASM_STATE)
    out[i], out[j] = out[j], out[i]  # two basins out of stamp order
    out += _period(last + 1, last, unstable)[-1:]  # the ASM's answer to the final reading
    out.append(_period(last, last, unstable)[1])  # the last pose again
    return out


def write_bag(run: Path, messages, sim: dict = SIM) -> Path:
    """``messages`` into a run directory's bag, as the recorder writes them (lockstep
    parameters beside it, so that ``hopper-bag check`` can verify it)."""
    (run / "params").mkdir(parents=True)
    doc = {contract.SIM_NODE: {"ros__parameters": sim}}
    (run / "params" / f"{contract.SIM_NODE}.yaml").write_text(yaml.safe_dump(doc))
    writer = BagWriter(run, custom_data=CUSTOM)
    for topic in dict.fromkeys(t for t, _ in messages):
        writer.add_topic(TopicInfo(topic, contract.TOPIC_TYPES[topic]))
    for k, (topic, data) in enumerate(messages):
        writer.write(topic, data, k)
    writer.close()
    return run


@pytest.mark.parametrize("unstable", [False, True])
def test_the_trial_of_the_recorded_bytes_is_the_bags_trial(tmp_path, unstable):
    messages = trial_messages(unstable=unstable)
    run = write_bag(tmp_path / "run", messages)
    kept = [(t, d) for t, d in messages if t in KEEP]
    live = trial_from_records(run, kept, CUSTOM)
    offline = load_trial(run)
    assert offline.report.complete and offline.custom == CUSTOM
    for f in dataclasses.fields(offline):
        if f.name != "report":  # the bag's own reading report
            assert getattr(live, f.name) == getattr(offline, f.name), f.name
    assert live.metrics.switches > 0 and live.metrics.unstable is unstable
    row, bag_row = summary_row(live), summary_row(offline)
    nan = [k for k, v in bag_row.items() if isinstance(v, float) and math.isnan(v)]
    assert nan == ([] if unstable else ["unstable_time_s"])
    assert {k: v for k, v in row.items() if k not in nan} == {
        k: v for k, v in bag_row.items() if k not in nan
    }
    assert all(math.isnan(row[k]) for k in nan)


def test_a_finished_trial_is_checked_once_and_summarised_from_its_bytes(tmp_path):
    """What the worker replies: the check's verdict, the row but its path, the custom
    data, the phases; the series for Fig. 10 beside the bag; the campaign's analysis of
    the stored row gives the bag's row, and reads no bag for it."""
    sim = {**SIM, "duration_s": 40 * 0.05}
    messages = [m for m in trial_messages() if m[0] != contract.TIP_STATE]
    run = write_bag(tmp_path / "campaign" / "run", messages, {**sim, "tip_rate_hz": 0.0})
    kept = [(t, d) for t, d in messages if t in KEEP]
    phases: dict = {}
    reply = summarise(run, kept, CUSTOM, None, phases)
    # no /clock in it: lost, said in the detail, and read whole all the same
    assert reply["bag_check"] == "lost" and "'/clock': -41" in reply["bag_check_detail"]
    assert "bag" not in reply["summary"] and reply["custom"] == CUSTOM
    assert set(phases) == {"check_s", "summary_s"} and (run / SERIES_FILE).is_file()
    out = tmp_path / "campaign"
    offline = analyse(out, tmp_path / "offline", figures=False)
    known = {run: {"summary": reply["summary"], "custom": reply["custom"]}}
    run.joinpath("run_0.mcap").rename(run / "gone")  # its bag is not read again
    stored = analyse(out, tmp_path / "stored", figures=True, known=known)
    assert _same(stored, offline)
    assert (tmp_path / "stored" / "summary.csv").read_text() == (
        tmp_path / "offline" / "summary.csv"
    ).read_text()


def test_a_bag_the_check_cannot_read_whole_gets_no_summary(tmp_path):
    messages = trial_messages()
    run = write_bag(tmp_path / "run", messages)
    (run / "metadata.yaml").write_text("rosbag2_bagfile_information: [1, 2\n")
    phases: dict = {}
    reply = summarise(run, [(t, d) for t, d in messages if t in KEEP], CUSTOM, None, phases)
    assert reply["bag_check"] == "bad metadata" and "summary" not in reply, reply
    assert "metadata.yaml" in reply["bag_check_detail"] and set(phases) == {"check_s"}


def _same(rows_a: list[dict], rows_b: list[dict]) -> bool:
    def key(v):
        return "nan" if isinstance(v, float) and math.isnan(v) else v

    return [{k: key(v) for k, v in r.items()} for r in rows_a] == [
        {k: key(v) for k, v in r.items()} for r in rows_b
    ]


def test_the_breakdown_of_a_campaign_shares_its_worker_time():
    """Every phase's share of jobs x wall, the serial parts counted for every worker,
    idle the rest: they sum to 1."""
    phases = {"trial_loop_s": 20.0, "startup_s": 0.5, "settle_s": 0.4, "close_s": 0.1,
              "check_s": 0.3, "summary_s": 0.05, "figure_s": 0.4, "campaign_s": 0.1}  # fmt: skip
    outcomes = [{"phases_s": phases | ({"worker_start_s": 1.0} if k < 2 else {})}
                for k in range(4)]  # fmt: skip
    marks = {"started_at_s": 101.0, "trials_done_at_s": 148.0, "analysed_at_s": 150.0}
    run = {"started_s": 100.0, "ended_s": 150.5, "wall_s": 50.5, "jobs": 2,
           "outcomes": outcomes, "marks": marks}  # fmt: skip
    shares = breakdown(run)
    assert list(shares)[: len(PHASES)] == list(PHASES.values())
    assert shares["trial loop"] == pytest.approx(80.0 / 101.0)
    assert shares["worker start"] == pytest.approx(2.0 / 101.0)
    assert shares["run_demo's start"] == pytest.approx(1.0 / 50.5)
    assert shares["analysis at the end"] == pytest.approx(2.0 / 50.5)
    assert shares["exit"] == pytest.approx(0.5 / 50.5)
    assert sum(shares.values()) == pytest.approx(1.0) and 0 < shares["idle"] < 0.1


def test_the_campaign_against_its_trials_own_physics_time():
    """Two workers, trials with 10 and 12 s of physics in loops of 11 and 13 s, a 14 s
    campaign: 14 / (22 / 2) and 24 / 22."""
    run = {"physics_s": [10.0, 12.0], "jobs": 2, "wall_s": 14.0,
           "outcomes": [{"phases_s": {"trial_loop_s": 11.0}},
                        {"phases_s": {"trial_loop_s": 13.0}}, {"status": "failed"}]}  # fmt: skip
    line = own_physics(run)
    assert "22.0 s / 2 = 11.0 s; campaign / it = 1.27; the trial loops / it = 1.09" in line


def test_a_stored_row_is_used_again_only_if_this_code_writes_the_same_one():
    """A run's stored summary row stands for its bag only when it was made by this
    version of the summary, with its columns; otherwise the bag is read again."""
    from hopper_sim.analysis.trials import SUMMARY_COLUMNS, SUMMARY_VERSION, stored_summary

    row = {c: 0 for c in SUMMARY_COLUMNS if c != "bag"}
    good = {"summary": row, "summary_version": SUMMARY_VERSION}
    assert stored_summary(good) == row
    assert stored_summary({"summary": row}) is None  # made before rows had a version
    assert stored_summary(good | {"summary_version": SUMMARY_VERSION - 1}) is None
    fewer = {k: v for k, v in row.items() if k != "min_distance_time_s"}
    assert stored_summary(good | {"summary": fewer}) is None  # a column since added
    assert stored_summary({}) is None
