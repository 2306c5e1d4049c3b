"""Every command line, fed random arguments and random bytes as its input files: never a
traceback, a bad input is exit 2 with one line on stderr, and nothing is written."""

from __future__ import annotations

import dataclasses
import shutil

import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from rclpy.serialization import serialize_message

from hopper_interfaces_msgs.msg import GoalDistance
from hopper_sim.analysis import modal
from hopper_sim.analysis.cli import main as analyze_main
from hopper_sim.bench import bench
from hopper_sim.common import contract
from hopper_sim.launch import campaign, composed, trial_runner
from hopper_sim.launch.demo import main as demo_main
from hopper_sim.nodes import foxglove_bridge
from hopper_sim.recording import replay_session
from hopper_sim.recording.bag import main as bag_main
from hopper_sim.recording.bag_writer import BagWriter, TopicInfo
from hopper_sim.recording.replay import main as replay_main
from hopper_sim.science import constant_omega, heading_rates
from hopper_sim.science.bearing.cli import main as bearing_main
from hopper_sim.science.calibration import run as calibration_run
from hopper_sim.science.calibration.cli import main as calibrate_main
from hopper_sim.science.characterize import main as characterize_main
from hopper_sim.science.goal import store as goal_store
from hopper_sim.science.goal.cli import main as goal_search_main
from hopper_sim.science.noise.cli import main as noise_scale_main
from hopper_sim.science.steering import main as steering_main
from hopper_sim.viewing import video
from hopper_sim.viewing.cli import main as render_main

# NaN, infinities, beyond a double, huge, negative, zero: every number an option may meet
NUMBERS = ["nan", "-nan", "inf", "-inf", "1e400", "1e308", "1e9", "-1", "-1e9", "0", "-0"]
WORDS = st.sampled_from([*NUMBERS, "x", "5:1:0", "0:1e9:1e-9", "a,b", "1,nan", "", "*", "--", "-"])
TEXT = st.text(alphabet=st.characters(blacklist_categories=("Cs", "Cc", "Zl", "Zp")), max_size=12)
TOKEN = st.one_of(WORDS, TEXT)


class WorkStarted(Exception):
    """A command line got past its checks and began its work (a run, a server, a video)."""


def started(*_a, **_k):
    raise WorkStarted


@pytest.fixture(autouse=True)
def no_work(monkeypatch):
    """Where each command line's work begins raises instead: every test here is parse-only,
    and an input that got through would fail it at once rather than run for minutes."""

    for owner, name in [
        (bench.rows, "bench_core"), (bench.rows, "bench_row"), (bench.rows, "bench_campaign"),
        (bench.rows, "bench_calibration"), (bench.instructions, "bench_instructions"),
        (constant_omega, "sweep"), (calibration_run.Calibration, "run"), (heading_rates, "run"),
        (campaign, "run_campaign"), (trial_runner.TrialGraph, "start"),
        (video, "frame_times"), (replay_session.rclpy, "init"), (foxglove_bridge, "main"),
        (composed, "init"), (modal.modal_check, "check_jacobian"), (modal.modal_model, "analyse"),
        (goal_store, "worker_pool"),
    ]:  # fmt: skip
        monkeypatch.setattr(owner, name, started)


# name -> (main, its options, what every argv must hold so that no valid run can start)
CLIS = {
    "hopper-bag": (bag_main, ["--out", "{work}"], ["{verb}", "{junk}"]),
    "hopper-replay": (
        replay_main,
        ["--rate", "--clock", "--topics", "--wait-for", "--start-offset", "--wait-timeout"],
        ["{junk}"],
    ),
    "hopper-analyze": (analyze_main, ["--out", "--no-figures", "--characterization"], ["{junk}"]),
    "hopper-calibrate": (
        calibrate_main,
        ["--generations", "--reading", "--jobs", "--seed", "--out"],
        ["--config", "{junk}"],
    ),
    "hopper-characterize": (
        characterize_main,
        ["--omegas", "--duration", "--jobs", "--out"],
        ["--model", "{junk}"],
    ),
    "hopper-steering": (
        steering_main,
        ["--duration", "--grid", "--jobs", "--out"],
        ["--model", "{junk}"],
    ),
    "hopper-render": (
        render_main,
        ["--speed", "--fps", "--start", "--end", "--width", "--height"],
        ["{junk}", "--out", "{work}/trial.mp4"],
    ),
    "hopper-demo": (
        demo_main,
        ["--sigma", "--duration", "--experiment", "--out", "--sigmas", "--omegas", "--grid"],
        ["--params", "{junk}"],
    ),
    "hopper-bench": (
        bench.main,
        [
            "--duration",
            "--campaign",
            "--campaign-duration",
            "--calibration-jobs",
            "--instructions",
            "--instructions-runs",
        ],
        ["--repeats", "0"],
    ),  # fmt: skip
    "hopper-foxglove": (foxglove_bridge.standalone, ["--host", "--relay-all"], ["--port", "-1"]),
    "hopper-modal": (modal.main, [], ["--model", "{junk}"]),  # --model '': the default body
    "hopper-composed": (composed.main, ["--nodes"], ["--nodes", "{junk}"]),
    "hopper-noise-scale": (
        noise_scale_main,
        ["ladder", "curve", "--sigmas", "--trials", "--duration", "--jobs", "--out", "--reuse"],
        ["curve", "--params", "{junk}"],
    ),
    "hopper-bearing": (
        bearing_main,
        ["gaits", "compare", "--duration", "--out", "--curve", "--campaign", "--gain"],
        ["gaits", "--params", "{junk}"],
    ),
    "hopper-goal-search": (
        goal_search_main,
        ["--candidate", "--held-out", "--noise-gain", "--jobs", "--noise-model"],
        ["score", "--out", "{work}", "--config", "{junk}"],
    ),
}


YAML_INPUTS = ("hopper-demo", "hopper-steering", "hopper-modal", "hopper-characterize",
               "hopper-calibrate", "hopper-noise-scale", "hopper-goal-search",
               "hopper-bearing")  # fmt: skip


def run_cli(main, argv, capsys) -> tuple[int, str]:
    code, _out, err = run_cli_out(main, argv, capsys)
    return code, err


def run_cli_out(main, argv, capsys) -> tuple[int, str, str]:
    try:
        code = main(argv)
    except SystemExit as e:
        code = e.code if isinstance(e.code, int) else 2
    out = capsys.readouterr()
    return code, out.out, out.err


@pytest.mark.parametrize("name", list(CLIS))
@settings(
    max_examples=60, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(data=st.data(), junk=st.binary(max_size=200))
def test_random_arguments_and_files_never_end_in_a_traceback(name, data, junk, tmp_path, capsys):
    main, options, anchor = CLIS[name]
    work = tmp_path / "w"
    work.mkdir(exist_ok=True)
    junk_file = work / "junk.yaml"
    # a YAML input must never be a valid one (the run would start): a NUL byte is never
    # valid YAML, whatever follows
    junk_file.write_bytes(b"\0" + junk if name in YAML_INPUTS else junk)
    before = sorted(p.name for p in work.rglob("*"))
    tokens = data.draw(
        st.lists(
            st.one_of(
                st.sampled_from(options) if options else st.nothing(),
                TOKEN.map(lambda t: t.replace("{", "(").replace("}", ")")),
                st.just(str(work / "out")),
            ),
            max_size=6,
        )
    )
    verb = data.draw(st.sampled_from(["info", "check", "recover"]))
    fill = {"junk": junk_file, "verb": verb, "work": work}
    argv = [a.format(**fill) for a in anchor] + [t.format(**fill) for t in tokens]
    if "--help" in argv or "-h" in argv:
        return
    code, err = run_cli(main, argv, capsys)
    assert "Traceback" not in err, (argv, err)
    assert code == 2, (argv, code, err)
    assert len(err.strip().splitlines()) == 1, (argv, err)
    assert sorted(p.name for p in work.rglob("*")) == before, argv


@pytest.mark.parametrize(
    "argv",
    [
        ["--foxglove-host", "0.0.0.0"],  # a host with no server
        ["--foxglove", "70000"],  # not a port
        ["--video", "--no-record"],  # nothing to render from
        ["--experiment", "noise-sweep", "--out", "x", "--foxglove"],  # one trial only
        ["--composition", "composed", "--foxglove"],  # nothing outside drives a composed trial
        ["--composition", "composed", "--controller", "none"],
    ],
)
def test_viewing_options_that_cannot_work_are_refused_before_anything_runs(argv, tmp_path, capsys):
    code, err = run_cli(demo_main, [*argv, "--bag", str(tmp_path / "run")], capsys)
    assert code == 2 and len(err.strip().splitlines()) == 1, err
    assert not (tmp_path / "run").exists()


# ------------------------------------------------------------ damaged metadata files
YAML_LEAF = st.one_of(
    st.none(), st.booleans(), st.integers(), st.floats(), st.text(max_size=8),
    st.sampled_from(["bag_0.mcap", "/etc/hostname", "../bag_0.mcap", "", "a\0b"]),
)  # fmt: skip
YAML_VALUE = st.recursive(
    YAML_LEAF,
    lambda inner: (
        st.lists(inner, max_size=3)
        | st.dictionaries(
            st.sampled_from(["rosbag2_bagfile_information", "relative_file_paths", "files", "x"]),
            inner,
            max_size=3,
        )
    ),
    max_leaves=8,
)
# not UTF-8, not YAML, YAML of any shape, and rosbag2's own shape holding anything
METADATA = st.one_of(
    st.binary(max_size=120),
    st.text(max_size=120).map(str.encode),
    YAML_VALUE.map(lambda v: yaml.safe_dump(v).encode()),
    YAML_VALUE.map(
        lambda v: yaml.safe_dump(
            {"rosbag2_bagfile_information": {"relative_file_paths": v}}
        ).encode()
    ),
    st.just(b"rosbag2_bagfile_information: {relative_file_paths: [a.mcap]}\nwhen: 2001-13-45\n"),
)
# a bag directory's readers: (main, argv after the bag directory, exit codes allowed)
BAG_READERS = {
    "hopper-bag info": (bag_main, ["info"], [], {2}),
    # 1: a run it cannot verify, its verdict line on stdout; 2: no run there at all
    "hopper-bag check": (bag_main, ["check"], [], {1, 2}),
    "hopper-bag recover": (bag_main, ["recover"], ["--out", "{work}/recovered"], {2}),
    "hopper-replay": (replay_main, [], [], {2}),
    "hopper-analyze": (analyze_main, [], ["--out", "{work}/out"], {2}),
    "hopper-render": (render_main, [], ["--out", "{work}/trial.mp4"], {2}),
}


@pytest.mark.parametrize("name", list(BAG_READERS))
@settings(
    max_examples=40, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(
    metadata=METADATA,
    params=st.one_of(METADATA, st.just(contract.ROLES["sim"].params_file.read_bytes())),
    mcap=st.binary(max_size=100),
)
def test_damaged_metadata_files_are_one_line_never_a_traceback(
    name, metadata, params, mcap, tmp_path, capsys
):
    main, before_bag, after_bag, codes = BAG_READERS[name]
    work = tmp_path / "w"
    shutil.rmtree(work, ignore_errors=True)
    run = work / "run"
    (run / "params").mkdir(parents=True)
    (run / "metadata.yaml").write_bytes(metadata)
    (run / "run_0.mcap").write_bytes(b"\x89MCAP0\r\n" + mcap)  # the magic, then garbage
    (run / "params" / f"{contract.SIM_NODE}.yaml").write_bytes(params)
    before = sorted(p.name for p in work.rglob("*"))
    argv = [*before_bag, str(run), *(a.format(work=work) for a in after_bag)]
    code, err = run_cli(main, argv, capsys)
    assert "Traceback" not in err, (argv, err)
    assert code in codes, (argv, code, err)
    assert len(err.strip().splitlines()) == (1 if code == 2 else 0), (argv, err)
    assert sorted(p.name for p in work.rglob("*")) == before, argv


@pytest.fixture(scope="module")
def bag(tmp_path_factory):
    """A small complete bag: 20 goal distances."""
    path = tmp_path_factory.mktemp("bag") / "bag"
    w = BagWriter(path)
    w.add_topic(TopicInfo(contract.GOAL_DISTANCE, "hopper_interfaces_msgs/msg/GoalDistance", []))
    for k in range(20):
        g = GoalDistance(distance_m=1.4 - k * 1e-3)
        g.header.stamp.sec, g.header.stamp.nanosec = divmod(k * 50_000_000, 10**9)
        w.write(contract.GOAL_DISTANCE, serialize_message(g), k * 50_000_000)
    w.close()
    return path


@pytest.mark.parametrize(
    "metadata",
    [b"\xff\xfe\x00binary", b"rosbag2_bagfile_information: [1, 2\n", b"- just\n- a list\n",
     b"rosbag2_bagfile_information: {relative_file_paths: []}\n",
     b"rosbag2_bagfile_information: {relative_file_paths: [/etc/hostname]}\n"],
)  # fmt: skip
def test_a_damaged_metadata_yaml_does_not_stop_a_bag_from_being_read(
    metadata, bag, tmp_path, capsys
):
    """The reader falls back to the bag's .mcap files: every message is still there, and
    one line says the metadata.yaml is damaged (exit 1: readable, to be recovered)."""
    copy = tmp_path / "bag"
    shutil.copytree(bag, copy)
    (copy / "metadata.yaml").write_bytes(metadata)
    code, out, err = run_cli_out(bag_main, ["info", str(copy)], capsys)
    assert code == 1 and err.count("\n") == 1, err
    assert f"{copy / 'metadata.yaml'}: " in err and "read the MCAP files directly" in err, err
    assert "Messages:          20" in out and "bag_0.mcap" in out, out


# ------------------------------------------------ each option checked before any work
@pytest.mark.parametrize(
    "main, argv, says",
    [
        (render_main, ["{bag}", "--out", "{work}/v.mp4", "--start", "nan"], "--start"),
        (render_main, ["{bag}", "--out", "{work}/v.mp4", "--end", "inf"], "--end"),
        (render_main, ["{bag}", "--out", "{work}/v.mp4", "--speed", "1e-300"], "--speed"),
        (replay_main, ["{bag}", "--start-offset", "nan"], "--start-offset"),
        (replay_main, ["{bag}", "--start-offset", "1e300"], "--start-offset"),
        (replay_main, ["{bag}", "--clock", "0"], "--clock"),
        (replay_main, ["{bag}", "--wait-timeout", "nan"], "--wait-timeout"),
        (replay_main, ["{bag}", "--rate", "inf"], "--rate"),
        (characterize_main, ["--duration", "nan", "--out", "{work}/c"], "--duration"),
        (characterize_main, ["--omegas", "1e9", "--out", "{work}/c"], "--omegas"),
        (characterize_main, ["--omegas", "0:50:1e-9", "--out", "{work}/c"], "--omegas"),
        (bench.main, ["--duration", "nan"], "--duration"),
        (bench.main, ["--duration", "-1"], "--duration"),
        (bench.main, ["--campaign", "a,b"], "--campaign"),
        (bench.main, ["--campaign-duration", "inf"], "--campaign-duration"),
        (demo_main, ["--experiment", "noise-sweep", "--sigmas", "nan", "--out", "{work}/o"],
         "--sigmas"),
        (demo_main, ["--experiment", "grid", "--grid", "k=1,nan", "--out", "{work}/o"], "--grid"),
        (demo_main, ["--activity", "bearings"], "--activity"),
        (demo_main, ["--experiment", "characterize", "--omegas", "0:inf:1", "--out", "{work}/o"],
         "--omegas"),
        (steering_main, ["--grid", "l_o_m=nan", "--out", "{work}/s"], "--grid"),
        (steering_main, ["--duration", "nan", "--out", "{work}/s"], "--duration"),
        (calibrate_main, ["--start", "{binary}", "--out", "{work}/cal"], "not valid YAML"),
        (foxglove_bridge.standalone, ["--port", "1e9"], "--port"),
    ],
)  # fmt: skip
def test_a_bad_option_is_refused_in_one_line_before_any_work(main, argv, says, bag, tmp_path,
                                                             capsys, monkeypatch):  # fmt: skip
    """Each of these once ran (or began to) before its value was looked at, or ended in
    a traceback: now one line, exit 2, nothing written."""
    monkeypatch.setattr(video, "load_motion", started)  # a video's work begins at its bag
    work = tmp_path / "w"
    work.mkdir()
    binary = tmp_path / "binary.yaml"
    binary.write_bytes(b"\xff\xfe\x00")
    code, err = run_cli(main, [a.format(bag=bag, work=work, binary=binary) for a in argv], capsys)
    lines = err.strip().splitlines()
    assert code == 2 and len(lines) == 1 and says in lines[0], (code, err)
    assert list(work.iterdir()) == []


def test_the_help_texts_say_the_defaults_of_the_node_yamls(tmp_path, monkeypatch, capsys):
    """The defaults in run_demo's help are read from the node YAMLs: change a YAML and
    the help says so."""
    asm = contract.ROLES["asm"]
    doc = yaml.safe_load(asm.params_file.read_text())
    doc[asm.node_name]["ros__parameters"]["sigma"] = 77.5
    changed = tmp_path / "asm_node.yaml"
    changed.write_text(yaml.safe_dump(doc))
    monkeypatch.setitem(contract.ROLES, "asm", dataclasses.replace(asm, params_file=changed))
    with pytest.raises(SystemExit):
        demo_main(["--help"])
    out = " ".join(capsys.readouterr().out.split())
    assert "ASM noise std (default: 77.5 in asm_node.yaml)" in out, out
    assert "sigma = 77.5" in out, out


def test_the_activity_option_reaches_the_asm_and_only_when_given():
    from hopper_sim.launch.demo_options import parse_args
    from hopper_sim.launch.demo_overrides import overrides_from

    assert overrides_from(parse_args(["--activity", "bearing"]))["asm"]["activity"] == "bearing"
    assert "activity" not in overrides_from(parse_args([]))["asm"]


@pytest.mark.parametrize("qos_yaml", ["[: {", "- 1\n- 2\n", "just a string", "{a: 1}"])
def test_a_damaged_qos_in_a_bags_channel_is_rewritten_best_effort_by_recover(
    qos_yaml, tmp_path, monkeypatch, capsys
):
    """A channel's offered_qos_profiles that is not YAML or not a list of mappings: the
    topic's QoS reads as none offered (best effort, volatile) and recover rewrites it."""
    from hopper_sim.recording import bag_writer
    from hopper_sim.recording.bag_reader import read_bag

    monkeypatch.setattr(bag_writer, "dump_qos_yaml", lambda _profiles: qos_yaml)
    src = tmp_path / "src"
    w = BagWriter(src)
    w.add_topic(TopicInfo(contract.GOAL_DISTANCE, "hopper_interfaces_msgs/msg/GoalDistance", []))
    w.write(contract.GOAL_DISTANCE, serialize_message(GoalDistance(distance_m=1.0)), 0)
    w.close()
    monkeypatch.undo()
    assert next(iter(read_bag(src))).topic.offered_qos == []
    code, out, err = run_cli_out(bag_main, ["recover", str(src), "--out", str(tmp_path / "r")],
                                 capsys)  # fmt: skip
    assert code == 0 and not err and "recovered 1 messages" in out, err
    assert next(iter(read_bag(tmp_path / "r"))).topic.offered_qos == []


def _yaml(path, doc) -> str:
    path.write_text(yaml.safe_dump(doc))
    return str(path)


def test_parameter_files_in_ros_form_merge_in_order_with_wildcards(tmp_path):
    """ROS 2's form (node names, /**) and the role form, several files merged in order as
    ROS merges --params-file arguments (a later value wins, a wildcard reaching each node
    that has the name), then -p and --ros-args -p."""
    from hopper_sim.launch.demo_options import parse_args
    from hopper_sim.launch.demo_overrides import overrides_from

    every = _yaml(tmp_path / "a.yaml", {"/**": {"ros__parameters": {"control_dt_s": 0.1}}})
    sim = _yaml(tmp_path / "b.yaml", {
        "/hopper_sim": {"ros__parameters": {"duration_s": 3.0, "control_dt_s": 0.04}},
        "hopper_asm": {"ros__parameters": {"sigma": 10.0}},
    })  # fmt: skip
    roles = _yaml(tmp_path / "c.yaml", {"asm": {"k": 2.0}})
    ros = _yaml(tmp_path / "d.yaml", {"/**/hopper_recorder": {"ros__parameters": {"topics": []}}})
    args = parse_args([
        "--params", every, sim, "--params", roles, "-p", "sim.goal_x_m=2", "--ros-args",
        "-p", "hopper_asm:sigma:=99.0", "-p", "seed:=5", "--params-file", ros,
    ])  # fmt: skip
    o = overrides_from(args)
    assert o["sim"] == {"control_dt_s": 0.04, "duration_s": 3.0, "goal_x_m": 2}
    assert o["asm"] == {"control_dt_s": 0.1, "sigma": 99.0, "k": 2.0, "seed": 5}
    assert o["recorder"] == {"topics": []} and args.controller == "asm"


def test_the_controller_a_runs_files_set_is_the_one_that_reruns():
    """Without --controller, the one controller the files set (a constant run's params/)."""
    from hopper_sim.launch.demo_options import parse_args
    from hopper_sim.launch.demo_overrides import overrides_from

    args = parse_args(["-p", "constant.omega_rad_s=30"])
    assert overrides_from(args)["constant"] == {"omega_rad_s": 30} and args.controller == "constant"


@pytest.mark.parametrize(
    "doc, argv, says",
    [
        ({"hopper_simm": {"ros__parameters": {"duration_s": 1.0}}}, [], "names no node"),
        ({"hopper_sim": {"ros__parameters": {"duration": 1.0}}}, [], "parameter 'duration'"),
        ({"/**": {"ros__parameters": {"no_such": 1}}}, [], "unknown parameter 'no_such'"),
        ({"hopper_sim": {"ros__parameters": {}, "x": 1}}, [], "must hold only"),
        ({"/**": {"ros__parameters": {"use_sim_time": True}}}, [], "set by the graph"),
        ({"hopper_sim": {"ros__parameters": {"duration_s": "long"}}}, [], "duration_s"),
        ({"sim": {"duration_s": 1.0}, "hopper_asm": {"ros__parameters": {}}}, [], "one form"),
        (None, ["-p", "sim.no_such=1"], "unknown parameter 'no_such'"),
        (None, ["-p", "nobody.x=1"], "must be ROLE.NAME=VALUE"),
        (None, ["-p", "sim.duration_s=-3"], "duration_s"),
        (None, ["--ros-args", "-r", "a:=b"], "only -p NAME:=VALUE and --params-file"),
        (None, ["--ros-args", "-p", "hopper_x:sigma:=1"], "names no node"),
        (None, ["--ros-args", "-p"], "needs a value"),
        (None, ["--domain-id", "233"], "--domain-id"),
        (None, ["--discovery", "everywhere"], "--discovery"),
        (None, ["--domain-id", "3", "--experiment", "grid", "--grid", "k=1", "--out",
                "{work}/o"], "a campaign leases its domains"),
    ],
)  # fmt: skip
def test_bad_parameter_files_and_values_are_one_line_and_write_nothing(
    doc, argv, says, tmp_path, capsys
):
    work = tmp_path / "w"
    work.mkdir()
    files = ["--params", _yaml(tmp_path / "p.yaml", doc)] if doc is not None else []
    argv = [a.format(work=work) for a in argv]
    code, err = run_cli(demo_main, ["--bag", str(work / "run"), *files, *argv], capsys)
    lines = err.strip().splitlines()
    assert code == 2 and len(lines) == 1 and says in lines[0], (code, err)
    assert list(work.iterdir()) == []


def test_a_bad_or_taken_ros_domain_id_is_one_line_and_writes_nothing(tmp_path, monkeypatch, capsys):
    from hopper_sim.launch.graph import DomainLease

    work = tmp_path / "w"
    work.mkdir()
    monkeypatch.setenv("ROS_DOMAIN_ID", "seven")
    code, err = run_cli(demo_main, ["--bag", str(work / "run")], capsys)
    assert code == 2 and "ROS_DOMAIN_ID='seven'" in err and len(err.splitlines()) == 1, err
    held = DomainLease()  # another graph of this host holds this domain
    try:
        monkeypatch.setenv("ROS_DOMAIN_ID", str(held.domain_id))
        code, err = run_cli(demo_main, ["--bag", str(work / "run")], capsys)
        assert code == 2 and "is in use by another hopper graph" in err, err
        code, err = run_cli(demo_main, ["--domain-id", str(held.domain_id), "--bag",
                                        str(work / "run")], capsys)  # fmt: skip
        assert code == 2 and "is in use by another hopper graph" in err, err
    finally:
        held.release()
    assert list(work.iterdir()) == []


def test_the_shells_ros_domain_id_is_honoured_and_said(tmp_path, monkeypatch, capsys):
    """An exported ROS_DOMAIN_ID is the graph's (as every ROS 2 tool takes it), and the
    printed line says where the domain came from; --domain-id wins over it."""
    from hopper_sim.launch.graph import DomainLease

    free = DomainLease()
    domain = free.domain_id
    free.release()
    monkeypatch.setenv("ROS_DOMAIN_ID", str(domain))
    with pytest.raises(WorkStarted):  # the graph built on that domain, about to start
        demo_main(["--bag", str(tmp_path / "run"), "--quiet"])
    out = capsys.readouterr().out
    assert f"(ROS_DOMAIN_ID={domain}, from the shell's ROS_DOMAIN_ID; discovery localhost)" in out
    other = DomainLease()
    mine = other.domain_id
    other.release()
    with pytest.raises(WorkStarted):
        demo_main(["--bag", str(tmp_path / "run2"), "--quiet", "--domain-id", str(mine)])
    assert f"(ROS_DOMAIN_ID={mine}, --domain-id;" in capsys.readouterr().out


def test_the_default_run_directory_is_under_the_current_one(tmp_path, monkeypatch, capsys):
    """./bags/trial_<date>_<time>, as ros2 bag record writes where the user stands."""
    monkeypatch.chdir(tmp_path)
    monkeypatch.delenv("ROS_DOMAIN_ID", raising=False)
    with pytest.raises(WorkStarted):
        demo_main(["--quiet"])
    out = capsys.readouterr().out
    (run,) = (tmp_path / "bags").iterdir()
    assert run.name.startswith("trial_") and f"run directory {run} " in out
    assert (run / "params" / f"{contract.SIM_NODE}.yaml").exists()
