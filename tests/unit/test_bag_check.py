"""``hopper-bag check`` on run directories written here (no ROS): what it verifies (counts,
log times against sim stamps) and that whatever it cannot verify is not a pass."""

from __future__ import annotations

import struct
from pathlib import Path

import pytest
import yaml

from hopper_sim.common import contract
from hopper_sim.recording.bag import CLOCK_TOLERANCE_S, Verdict, check
from hopper_sim.recording.bag import main as bag_main
from hopper_sim.recording.bag_writer import BagWriter, TopicInfo

SIM = {"mode": "lockstep", "duration_s": 1.0, "control_dt_s": 0.05, "tip_rate_hz": 100.0,
       "marker_rate_hz": 0.0, "state_rate_hz": 0.0}  # fmt: skip
JUMP_NS = 1_797_782_035 * 10**9  # the wall clock's epoch time a recorder's log times took


def stamped(t_ns: int) -> bytes:
    """A little-endian CDR message that starts with a stamp (a header's, /clock's)."""
    return b"\x00\x01\x00\x00" + struct.pack("<iI", *divmod(t_ns, 10**9)) + b"\x00" * 8


def write_run(run: Path, sim: dict = SIM, jump_from_s: float | None = None) -> Path:
    """A run directory as run_demo leaves it, holding exactly what a trial of ``sim``
    publishes, logged at each message's stamp; from ``jump_from_s`` on, logged at a wall
    clock instead (a recorder whose use_sim_time was switched off)."""
    params = run / "params"
    params.mkdir(parents=True)
    doc = {contract.SIM_NODE: {"ros__parameters": sim}}
    (params / f"{contract.SIM_NODE}.yaml").write_text(yaml.safe_dump(doc))
    want = contract.expected_counts(
        sim["duration_s"], sim["control_dt_s"], sim["tip_rate_hz"], sim["marker_rate_hz"]
    )
    want[contract.TRIAL_STATUS] = round(sim["duration_s"] / sim["control_dt_s"]) + 1
    msgs = []
    for topic, n in want.items():
        period_ns = round(sim["duration_s"] * 1e9 / (n if topic == contract.TIP_STATE else n - 1))
        msgs += [(i * period_ns, topic) for i in range(n)]
    writer = BagWriter(run, compression="none")
    for topic in want:
        writer.add_topic(TopicInfo(topic, contract.TOPIC_TYPES[topic], definition=""))
    for t_ns, topic in sorted(msgs):
        jumped = jump_from_s is not None and t_ns >= jump_from_s * 1e9
        writer.write(topic, stamped(t_ns), t_ns + JUMP_NS if jumped else t_ns)
    writer.close()
    return run


def run_cli(argv, capsys) -> tuple[int, str, str]:
    capsys.readouterr()
    code = bag_main(argv)
    out = capsys.readouterr()
    return code, out.out, out.err


def test_a_whole_run_checks_ok(tmp_path, capsys):
    run = write_run(tmp_path / "run")
    result = check(run)
    assert result.verdict is Verdict.OK and result.rows[contract.TIP_STATE] == (100, 100)
    assert run_cli(["check", str(run)], capsys)[:2] == (0, "run: ok\n1 ok\n")


def test_a_log_clock_that_left_the_sim_stamps_is_not_ok(tmp_path, capsys):
    """The counts all match, but from 0.5 s on the log times are the wall clock's."""
    run = write_run(tmp_path / "run", jump_from_s=0.5)
    result = check(run)
    assert result.verdict is Verdict.CLOCK and result.verdict.failed, result
    assert "stamped 0.500 s was logged at 1797782035.500 s" in result.reason
    assert f"more than {CLOCK_TOLERANCE_S} s apart" in result.reason
    code, out, _ = run_cli(["check", str(run)], capsys)
    assert code == 1 and out.startswith("run: clock: a ") and out.endswith("1 clock\n")
    code, _, _ = run_cli(["check", str(run), "--skip-unverifiable"], capsys)
    assert code == 1  # a verified failure is never skipped


def truncate(mcap: Path) -> None:
    mcap.write_bytes(mcap.read_bytes()[: mcap.stat().st_size // 2])


def flip(mcap: Path) -> None:
    data = bytearray(mcap.read_bytes())
    data[len(data) // 3] ^= 0x10  # inside the chunk of messages: its CRC no longer holds
    mcap.write_bytes(bytes(data))


@pytest.mark.parametrize(
    "damage, word",
    [(truncate, "incomplete: "), (flip, "incomplete: "), (None, "not lockstep: ")],
)
def test_what_check_cannot_verify_fails_unless_skipped(tmp_path, capsys, damage, word):
    sim = SIM if damage else {**SIM, "mode": "realtime"}
    run = write_run(tmp_path / "run", sim)
    if damage:
        damage(run / "run_0.mcap")
    result = check(run)
    assert not result.verdict.verified and str(result).startswith(word), result
    code, out, _ = run_cli(["check", str(run)], capsys)
    assert code == 1 and out.startswith(f"run: {word}"), out
    code, out, _ = run_cli(["check", str(run), "--skip-unverifiable"], capsys)
    assert code == 0 and out.startswith(f"run: skipped: {word}") and out.endswith("1 skipped\n")


def test_a_campaign_with_a_damaged_run_fails_and_says_which(tmp_path, capsys):
    campaign = tmp_path / "campaign"
    write_run(campaign / "a")
    truncate(write_run(campaign / "b") / "b_0.mcap")
    (campaign / "c" / "params").mkdir(parents=True)  # no simulator parameters: not a run
    code, out, _ = run_cli(["check", str(campaign)], capsys)
    lines = out.splitlines()
    assert code == 1 and lines[0] == "a: ok", out
    assert lines[1].startswith("b: incomplete: ") and "PARTIAL" in lines[1], out
    assert lines[2].startswith("c: not a run: ") and lines[3] == "1 incomplete, 1 not a run, 1 ok"
    assert run_cli(["check", str(campaign), "--skip-unverifiable"], capsys)[0] == 0


def test_a_directory_holding_no_run_is_bad_input(tmp_path, capsys):
    empty = tmp_path / "empty"
    empty.mkdir()
    code, out, err = run_cli(["check", str(empty)], capsys)
    assert code == 2 and out == "" and err.count("\n") == 1 and "no run here" in err, err
