"""Bad input never reaches the motor, bad configuration is named, bad files are reported."""

from __future__ import annotations

import math
import random
import shutil
import sys

import pytest
from conftest import REPO
from hypothesis import given, settings
from hypothesis import strategies as st
from rclpy.serialization import serialize_message

from hopper_asm.asm_params import ASM_SPECS, CONSTANT_SPECS
from hopper_interfaces_msgs.msg import GoalDistance, TipState
from hopper_sim.analysis.trials import load_trial
from hopper_sim.body.command_filter import CommandFilter
from hopper_sim.body.robot_params import GROUND_SPECS, ROBOT_SPECS
from hopper_sim.common.param_spec import ParameterError, validate
from hopper_sim.nodes.recorder_params import RECORDER_SPECS
from hopper_sim.nodes.sim_params import SIM_SPECS
from hopper_sim.recording.bag_reader import BagError, ReadReport, read_bag
from hopper_sim.recording.bag_writer import BagWriter, TopicInfo

LO, HI = 0.0, 100.0


@settings(max_examples=500, deadline=None)
@given(omega=st.floats(allow_nan=True, allow_infinity=True, width=64))
def test_applied_omega_always_within_limits(omega):
    f = CommandFilter(LO, HI, log=lambda _m: None)
    if f.accept(omega, 0, 0, 0):
        assert math.isfinite(omega) and LO <= omega <= HI
    else:
        assert sum(f.rejected.values()) == 1


ALL_SPECS = [SIM_SPECS, ASM_SPECS, CONSTANT_SPECS, RECORDER_SPECS, ROBOT_SPECS, GROUND_SPECS]


def good_value(spec):
    if spec.choices:
        return spec.choices[0]
    if spec.kind is bool:
        return True
    if spec.kind is str:
        return "x"
    mid = spec.lo if spec.lo is not None else 0.0
    if spec.kind is list and spec.item is str:
        return ["x"] * (spec.length or (1, 1))[0]
    if spec.kind is list:
        return [mid] * (spec.length or (1, 1))[0]
    return int(math.ceil(mid)) if spec.kind is int else float(mid)


def bad_values(spec):
    if spec.kind is list and spec.item is str:  # None is how ROS gives an empty list
        empty_ok = (spec.length or (1, 1))[0] == 0
        return [{"a": 1}, "x", 3.0, [1], [2.5, "x"], *([] if empty_ok else [None, []])]
    out = [None, {"a": 1}]
    if spec.kind in (int, float):
        out += ["3", math.nan, math.inf, True]
        if spec.lo is not None:
            out.append(spec.lo - 1.0)
        if spec.hi is not None:
            out.append(spec.hi * 2 + 1.0)
        if spec.kind is int:
            out.append(1.5)
    elif spec.kind is list:
        out += [[], ["a"], [math.nan] * (spec.length or (1, 1))[0], 3.0]
    elif spec.kind is bool:
        out += ["true", 1]
    elif spec.choices:
        out += ["no-such-choice", 1]
    else:
        out += [1, 2.5]
    return out


@pytest.mark.parametrize(
    "specs", ALL_SPECS, ids=["sim", "asm", "constant", "recorder", "robot", "ground"]
)
def test_every_parameter_has_a_type_and_range_and_a_bad_one_is_named(specs):
    good = {s.name: good_value(s) for s in specs}
    validate(good, specs, "node")
    for s in specs:
        for bad in bad_values(s):
            with pytest.raises(ParameterError) as e:
                validate({**good, s.name: bad}, specs, "node")
            msg = str(e.value)
            assert f"'{s.name}'" in msg and "must be" in msg and "\n" not in msg
    with pytest.raises(ParameterError, match="unknown parameter 'typo'"):
        validate({**good, "typo": 1}, specs, "node")


@pytest.fixture(scope="module")
def small_bag(tmp_path_factory):
    """A bag written by the recorder's writer (chunk CRCs on, several chunks)."""
    bag = tmp_path_factory.mktemp("fuzz") / "bag"
    w = BagWriter(bag)
    w.add_topic(
        TopicInfo(
            "/hopper/goal_distance", "hopper_interfaces_msgs/msg/GoalDistance", [], "RIHS01_x"
        )
    )
    w.add_topic(TopicInfo("/hopper/tip_state", "hopper_interfaces_msgs/msg/TipState", [], ""))
    for k in range(300):
        g = GoalDistance(distance_m=1.4 - k * 1e-3)
        g.header.stamp.sec, g.header.stamp.nanosec = divmod(k * 50_000_000, 10**9)
        w.write("/hopper/goal_distance", serialize_message(g), k * 50_000_000)
        for j in range(10):
            t = TipState()
            t.position.x = float(k + j)
            w.write("/hopper/tip_state", serialize_message(t), k * 50_000_000 + j * 5_000_000)
        if k % 50 == 49:
            w.flush()  # a chunk per 50 steps
    w.close()
    return bag


def read_all(path):
    report = ReadReport()
    n = sum(1 for _ in read_bag(path, report))
    return n, report


def test_intact_bag_reads_complete(small_bag):
    n, report = read_all(small_bag)
    assert report.complete and n == 3300


def test_truncations_give_a_clear_error_or_a_labelled_partial_result(small_bag, tmp_path):
    data = (small_bag / "bag_0.mcap").read_bytes()
    rng = random.Random(1)
    cuts = sorted({rng.randrange(0, len(data)) for _ in range(300)} | {0, 7, 8, len(data) - 1})
    previous = -1
    for cut in cuts:
        f = tmp_path / "cut.mcap"
        f.write_bytes(data[:cut])
        try:
            n, report = read_all(f)
        except BagError as e:
            assert "not an MCAP file" in str(e)
            continue
        assert not report.complete and report.problems
        assert n >= previous or previous == -1  # a longer file never yields fewer messages
        previous = n
        trial = load_trial(f)  # the analysis copes too, and says so
        assert not trial.report.complete


def test_bit_flips_never_hang_or_crash(small_bag, tmp_path):
    data = bytearray((small_bag / "bag_0.mcap").read_bytes())
    original = [(m.topic.name, m.log_time_ns, bytes(m.data)) for m in read_bag(small_bag)]
    original_set = set(original)
    rng = random.Random(2)
    outcomes = {"complete": 0, "partial": 0, "error": 0}
    for _ in range(100):
        flipped = bytearray(data)
        i = rng.randrange(len(flipped))
        flipped[i] ^= 1 << rng.randrange(8)
        f = tmp_path / "flip.mcap"
        f.write_bytes(bytes(flipped))
        try:
            report = ReadReport()
            got = [(m.topic.name, m.log_time_ns, bytes(m.data)) for m in read_bag(f, report)]
        except BagError:
            outcomes["error"] += 1
            continue
        outcomes["complete" if report.complete else "partial"] += 1
        if report.complete:  # the flip hit nothing a message depends on: all intact
            assert got == original
        else:  # what is read is what was written, up to where the damage begins
            assert report.problems and "PARTIAL" in report.describe()
            assert all(m in original_set for m in got)
    assert outcomes["partial"] > 0


def test_non_mcap_and_missing_files_are_clear_errors(tmp_path):
    junk = tmp_path / "junk.mcap"
    junk.write_text("not a bag at all\n")
    with pytest.raises(BagError, match="not an MCAP file"):
        read_all(junk)
    with pytest.raises(BagError, match="no such bag"):
        read_all(tmp_path / "missing")
    empty_dir = tmp_path / "empty"
    empty_dir.mkdir()
    with pytest.raises(BagError, match="no .mcap files"):
        read_all(empty_dir)


def test_cli_tools_report_bad_files_without_traceback(small_bag, tmp_path):
    import subprocess
    import sys

    junk = tmp_path / "junk.mcap"
    junk.write_bytes(b"\x89MCAP0\r\n" + b"\xff" * 100)  # the magic, then garbage
    cut = tmp_path / "cut"
    shutil.copytree(small_bag, cut)
    data = (cut / "bag_0.mcap").read_bytes()
    (cut / "bag_0.mcap").write_bytes(data[: len(data) // 2])
    for args in (
        ["-m", "hopper_sim.analysis.cli", str(junk), "--out", str(tmp_path / "a")],
        ["-m", "hopper_sim.recording.bag", "info", str(tmp_path / "nothing.mcap")],
        ["-m", "hopper_sim.recording.replay", str(tmp_path / "nothing.mcap")],
        ["-m", "hopper_sim.recording.bag", "info", str(cut)],
    ):
        out = subprocess.run([sys.executable, *args], capture_output=True, text=True, timeout=120)
        assert "Traceback" not in out.stderr, out.stderr
        assert out.returncode != 0 or "PARTIAL" in out.stdout + out.stderr


def test_bag_check_tells_lost_from_extra():
    from hopper_sim.recording.bag_check import Verdict, verdict

    assert verdict({"/a": (10, 10), "/b": (5, 5)}) is Verdict.OK
    assert verdict({"/a": (10, 9), "/b": (5, 6)}) is Verdict.LOST  # a loss is never hidden
    assert verdict({"/a": (10, 10), "/b": (5, 6)}) is Verdict.EXTRA


BAD_DEMO_INPUTS = [
    (["--params", "{params}"], "sim: [1, 2\n", "not valid YAML"),
    (["--params", "{params}"], "- sim\n- asm\n", "must be a mapping of roles"),
    (["--params", "{missing}"], None, "No such file"),
    (["--experiment", "noise-sweep", "--sigmas", "a,b", "--out", "{out}"], None, "--sigmas: 'a,b'"),
    (["--experiment", "characterize", "--omegas", "5:1:0", "--out", "{out}"], None, "--omegas"),
    (["--controller", "constant", "--omega", "500"], None, "outside what the simulator accepts"),
]


@pytest.mark.parametrize("argv, params_text, said", BAD_DEMO_INPUTS)
def test_run_demo_bad_input_is_one_line_exit_2_and_writes_nothing(
    tmp_path, argv, params_text, said
):
    import subprocess

    params = tmp_path / "p.yaml"
    if params_text is not None:
        params.write_text(params_text)
    bag, out = tmp_path / "bag", tmp_path / "out"
    fill = {"params": str(params), "missing": str(tmp_path / "nope.yaml"), "out": str(out)}
    args = [a.format(**fill) for a in argv]
    r = subprocess.run(
        [sys.executable, str(REPO / "run_demo.py"), *args, "--bag", str(bag), "--quiet"],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert r.returncode == 2, r.stderr
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and said in lines[0] and "Traceback" not in r.stderr, r.stderr
    assert not bag.exists() and not out.exists()


def test_run_demo_refuses_a_bag_that_holds_a_run_before_touching_it(tmp_path):
    import subprocess

    run = tmp_path / "old"
    (run / "params").mkdir(parents=True)
    (run / "params" / "hopper_sim.yaml").write_text("kept: true\n")
    before = sorted(p.name for p in run.rglob("*"))
    r = subprocess.run(
        [sys.executable, str(REPO / "run_demo.py"), "--bag", str(run), "--duration", "1"],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert r.returncode == 2 and "already holds a run" in r.stderr, r.stderr
    assert sorted(p.name for p in run.rglob("*")) == before
    assert (run / "params" / "hopper_sim.yaml").read_text() == "kept: true\n"


def test_a_topic_of_an_uninstalled_type_is_refused_and_the_bag_still_splits(tmp_path):
    """add_topic refuses a type with no installed definition (LookupError, the recorder
    leaves the topic out) and keeps nothing of it: the next file of a split bag starts
    with the other topics only."""
    w = BagWriter(tmp_path / "bag", max_file_duration_ns=30)  # a file per 30 ns of log time
    with pytest.raises(LookupError):
        w.add_topic(TopicInfo("/x", "no_such_pkg/msg/Nothing", [], ""))
    w.add_topic(TopicInfo("/hopper/tip_state", "hopper_interfaces_msgs/msg/TipState", [], ""))
    for k in range(100):
        w.write("/hopper/tip_state", serialize_message(TipState()), k)
    w.close()
    assert len(w.files) > 1 and "/x" not in w.topics
    n, report = read_all(tmp_path / "bag")
    assert n == 100 and report.complete


class _FillsUp:
    """A file that takes ``room`` bytes, then fails as a full disk does."""

    def __init__(self, stream, room: int):
        self.stream, self.room = stream, room

    def write(self, data) -> int:
        if len(data) > self.room:
            raise OSError(28, "No space left on device")
        self.room -= len(data)
        return self.stream.write(data)

    def __getattr__(self, name):
        return getattr(self.stream, name)


def test_a_full_disk_is_an_oserror_and_the_flushed_part_stays_readable(tmp_path):
    """The disk fills up between two flushes: the write or flush that meets it raises the
    OSError itself (errno ENOSPC, 'disk full'), and so does every write after; abandoning
    the bag then raises nothing (the MCAP writer never sees the failure, whose close would
    otherwise panic) and leaves every message flushed before readable, with the custom
    data."""
    w = BagWriter(tmp_path / "bag", custom_data={"sigma": "150.0"})
    w.add_topic(TopicInfo("/hopper/tip_state", "hopper_interfaces_msgs/msg/TipState", [], ""))
    data = serialize_message(TipState())
    for k in range(200):
        w.write("/hopper/tip_state", data, k)
    w.flush()
    w._file.stream = _FillsUp(w._file.stream, room=64)
    with pytest.raises(OSError) as e:
        for k in range(200, 100_000):
            w.write("/hopper/tip_state", data, k)
            if k % 100 == 0:
                w.flush()
    assert e.value.errno == 28 and BagWriter.failure(e.value) == "disk full"
    with pytest.raises(OSError):
        w.write("/hopper/tip_state", data, 10**6)
    w.abandon()
    assert not (tmp_path / "bag" / "metadata.yaml").exists()
    report = ReadReport()
    got = list(read_bag(tmp_path / "bag", report))
    assert len(got) >= 200 and not report.complete
    assert [m.log_time_ns for m in got[:200]] == list(range(200))
    assert report.custom_data == {"sigma": "150.0"}


def test_write_many_writes_what_write_writes(tmp_path):
    """A batch (the composed recorder's) gives the bag one write per message gives: the
    same messages, log times (kept monotonic), counts and metadata; with files split, the
    same files too."""
    data = [serialize_message(TipState()), serialize_message(GoalDistance(distance_m=1.0))]
    topics = [
        ("/hopper/tip_state", "hopper_interfaces_msgs/msg/TipState"),
        ("/hopper/goal_distance", "hopper_interfaces_msgs/msg/GoalDistance"),
    ]
    times = [5, 3, 7, 7, 12, 40, 41, 90, 95, 96]  # one out of order: kept monotonic
    messages = [(topics[k % 2][0], data[k % 2], t) for k, t in enumerate(times)]
    for split in (0, 30):
        bags = []
        for way in ("one", "many"):
            w = BagWriter(tmp_path / f"{way}{split}", max_file_duration_ns=split)
            for name, type_ in topics:
                w.add_topic(TopicInfo(name, type_, [], ""))
            if way == "one":
                for m in messages:
                    w.write(*m)
            else:
                w.write_many(messages[:4])
                w.write_many(messages[4:])
            w.close()
            got = [(m.topic.name, m.data, m.log_time_ns) for m in read_bag(w.dir, ReadReport())]
            meta = (w.dir / "metadata.yaml").read_text().replace(way, "")
            bags.append((got, meta, [f.path.replace(way, "") for f in w.files]))
        assert bags[0] == bags[1]
        assert [t for *_, t in bags[0][0]] == [5, 5, 7, 7, 12, 40, 41, 90, 95, 96]
        assert len(bags[0][2]) == (1 if not split else 3)
