"""Integration: the real node graph over Fast DDS, nodes as separate processes."""

from __future__ import annotations

import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from conftest import REPO, wait_for
from geometry_msgs.msg import PoseStamped
from ros_helpers import participant_waits

from hopper_interfaces_msgs.msg import AsmState, GoalDistance, RotorCommand, TipState, TrialStatus
from hopper_sim.body.native_step import PLUGIN_ENV
from hopper_sim.common import contract
from hopper_sim.common.contract import ROLES
from hopper_sim.common.ros_time import stamp_ns
from hopper_sim.launch.trial_runner import write_params
from hopper_sim.ros import qos

DURATION_S = 2.0


def start(graph, role, tmp_path, overrides, use_sim_time):
    module = ROLES[role].module
    params = write_params(role, tmp_path, overrides)
    return graph.start_module(
        role,
        module,
        [
            "--ros-args",
            "--params-file",
            str(params),
            "-p",
            f"use_sim_time:={str(use_sim_time).lower()}",
        ],
    )


def collect_all(ros):
    return {
        "pose": ros.collect(PoseStamped, contract.POSE, qos.STREAM),
        "tip": ros.collect(TipState, contract.TIP_STATE, qos.STREAM),
        "goal": ros.collect(GoalDistance, contract.GOAL_DISTANCE, qos.CONTROL),
        "cmd": ros.collect(RotorCommand, contract.ROTOR_COMMAND, qos.CONTROL),
        "asm": ros.collect(AsmState, contract.ASM_STATE, qos.STREAM),
        "status": ros.collect(TrialStatus, contract.TRIAL_STATUS, qos.CONTROL),
    }


def sim_overrides():
    # The test participant must be subscribed before the first step.
    return {
        "duration_s": DURATION_S,
        **participant_waits(
            contract.TIP_STATE, contract.POSE, contract.ASM_STATE, contract.ROTOR_COMMAND
        ),
    }


def wait_finished(got, graph):
    wait_for(
        lambda: any(s.phase == TrialStatus.PHASE_FINISHED for s in got["status"]) or graph.failed(),
        120,
        "the trial to finish",
    )
    assert not graph.failed(), [n.log_tail() for n in graph.failed()]


def probe_until_state(ros, got) -> None:
    """Readings stamped before t_0 (each later than the last, the last a period or less
    before t_0), one at a time, until the ASM's state for one arrives: its writer has
    matched this test's reader. Why: AsmState is volatile, a state published before the
    writer's match is lost, and the reader's match, which the test can see, may come first
    (the simulator's start covered the gap only by taking longer)."""
    pub = ros.publisher(GoalDistance, contract.GOAL_DISTANCE, qos.CONTROL)
    ros.wait_matched(pub)
    deadline = time.monotonic() + 30
    for k in range(1, 1000):
        assert time.monotonic() < deadline, "no AsmState within 30 s of probe readings"
        m = GoalDistance(distance_m=2**0.5)
        m.header.stamp.sec, m.header.stamp.nanosec = divmod(-50_000_000 // k, 10**9)
        pub.publish(m)
        answered = time.monotonic() + 0.5  # the state follows its reading closely
        while not got["asm"] and time.monotonic() < answered:
            time.sleep(0.01)
        if got["asm"]:
            return


def test_lockstep_sim_and_asm(graph, ros, tmp_path):
    """The simulator and the ASM in lockstep: a reading every period from t_0, each
    answered by a command and a state stamped with it (what the probe readings before
    t_0 got is left out)."""
    got = collect_all(ros)
    start(graph, "asm", tmp_path, {"sigma": 150.0, "seed": 4}, True)
    probe_until_state(ros, got)
    sim = start(graph, "sim", tmp_path, sim_overrides(), False)
    wait_finished(got, graph)
    wait_for(lambda: sim.returncode() is not None, 30, "the simulator to exit")
    assert sim.returncode() == 0
    for key in ("goal", "cmd", "asm"):  # the trial's: from t_0 on
        got[key] = [m for m in list(got[key]) if stamp_ns(m.header.stamp) >= 0]
    steps = round(DURATION_S / 0.05)
    goal_stamps = sorted({stamp_ns(g.header.stamp) for g in got["goal"]})
    assert len(goal_stamps) == steps + 1  # readings at t_0 .. t_N
    assert goal_stamps == [k * 50_000_000 for k in range(steps + 1)]
    # every reading the simulator acted on was answered, stamped with that reading's
    # time (the final reading may be answered too, after the trial ended)
    cmd_stamps = sorted({stamp_ns(c.header.stamp) for c in got["cmd"]})
    assert cmd_stamps[:steps] == goal_stamps[:-1] and set(cmd_stamps) <= set(goal_stamps)
    assert sorted(stamp_ns(a.header.stamp) for a in got["asm"]) == cmd_stamps
    assert abs(got["goal"][0].distance_m - 2**0.5) < 0.01
    assert len(got["tip"]) >= 0.95 * DURATION_S * 100  # tip_rate_hz (sim_node.yaml)
    assert len(got["pose"]) >= steps
    first = got["asm"][0]
    assert list(first.attractors_rad_s) == [27.5, 42.5] and first.sigma == 150.0
    assert abs(first.activity - 1 / first.distance_m) < 1e-9


def test_constant_controller_swaps_in(graph, ros, tmp_path):
    got = collect_all(ros)
    start(graph, "constant", tmp_path, {"omega_rad_s": 33.0}, True)
    # matched with the controller's publisher before the first step (a 2 s trial takes
    # well under a second here: a late match would see its commands only as history)
    ros.wait_publishers_matched(contract.ROTOR_COMMAND, timeout_s=30)
    start(graph, "sim", tmp_path, sim_overrides(), False)
    wait_finished(got, graph)
    # every reading answered (the answer to the final one may come after the final
    # status), by the constant controller alone
    readings = {stamp_ns(g.header.stamp) for g in got["goal"]}
    answered = lambda: readings <= {stamp_ns(c.header.stamp) for c in list(got["cmd"])}  # noqa: E731
    wait_for(answered, 10, "an answer to every reading")
    assert {c.omega_rad_s for c in got["cmd"]} == {33.0}
    assert {c.controller for c in got["cmd"]} == {contract.CONSTANT_NODE}


def test_outside_controller_example_drives_the_simulator(graph, ros, tmp_path):
    got = collect_all(ros)
    example = REPO / "hopper_asm" / "examples" / "outside_controller.py"
    graph.start("outside", [sys.executable, str(example)])
    start(graph, "sim", tmp_path, sim_overrides(), False)
    wait_finished(got, graph)
    commands = {stamp_ns(c.header.stamp): c.omega_rad_s for c in got["cmd"]}
    assert set(commands.values()) <= {27.5, 42.5}
    assert set(stamp_ns(g.header.stamp) for g in got["goal"]) >= set(commands)
    assert len(commands) >= round(DURATION_S / 0.05)


def test_asm_node_from_a_fake_sensor_matches_the_core(graph, ros, tmp_path):
    """Readings with known distances from the test process: the node's commands and
    AsmState equal the core ASM's with the same seed, step by step.

    AsmState is volatile: a state published before the node's writer has matched this
    test's reader is lost, and the reader's match (which the test can see) may come
    first. So the test sends warm-up readings, each answered, until a state arrives (the
    writer matched); the core steps over them too, and from there every state must come."""
    import numpy as np

    from hopper_asm.asm import Asm
    from hopper_asm.asm_params import asm_config
    from hopper_interfaces_msgs.msg import GoalDistance as GD
    from hopper_sim.common.ros_time import to_stamp

    cmds = ros.collect(RotorCommand, contract.ROTOR_COMMAND, qos.CONTROL)
    states = ros.collect(AsmState, contract.ASM_STATE, qos.STREAM)
    start(graph, "asm", tmp_path, {"sigma": 200.0, "seed": 9}, True)
    pub = ros.publisher(GD, contract.GOAL_DISTANCE, qos.CONTROL)
    ros.wait_matched(pub)
    period_ns = 50_000_000

    def send(k: int, d: float, times: int = 1) -> None:
        m = GD(distance_m=float(d))
        m.header.stamp = to_stamp(k * period_ns)
        for _ in range(times):
            n = len(cmds)
            pub.publish(m)
            wait_for(lambda n=n: len(cmds) > n, 20, f"the command for reading {k}")

    warm, deadline = 0, time.monotonic() + 30
    while not states:  # each warm-up reading is answered; its state says the writer matched
        assert time.monotonic() < deadline, "no AsmState within 30 s of warm-up readings"
        send(warm, 1.4)
        warm += 1
        answered = time.monotonic() + 0.2  # the state follows its command closely
        while not states and time.monotonic() < answered:
            time.sleep(0.01)
    first = len(cmds)
    distances = np.linspace(1.4, 0.6, 60)
    resent = set(range(5, 60, 10))  # the lockstep simulator re-sends a reading it waits on
    for k, d in enumerate(distances):
        send(warm + k, d, 2 if k in resent else 1)
    bad = GD(distance_m=float("nan"))
    bad.header.stamp = to_stamp((warm + 60) * period_ns)
    pub.publish(bad)  # an invalid reading is not answered ...
    send(warm + 61, 0.6)  # ... and the next valid one still is

    def main_states() -> list:
        return [s for s in states if stamp_ns(s.header.stamp) >= warm * period_ns]

    wait_for(lambda: len(main_states()) >= 61, 20, "61 AsmState messages")
    main = main_states()
    # a repeated reading gets one identical extra command, and no step of its own
    by_stamp: dict[int, list[float]] = {}
    for c in cmds[first:]:
        by_stamp.setdefault(stamp_ns(c.header.stamp) // period_ns - warm, []).append(c.omega_rad_s)
    assert {k for k, v in by_stamp.items() if len(v) == 2} == resent
    assert all(len(set(v)) == 1 for v in by_stamp.values())
    core = Asm(asm_config(sigma=200.0), rng=9)  # the same seed: no extra random draw
    warmed = [core.step(1.4, 0.05) for _ in range(warm)]
    assert [c.omega_rad_s for c in cmds[:first]] == [
        min(max(e.omega_rad_s, 0.0), 100.0) for e in warmed
    ]
    expected = [core.step(float(d), 0.05) for d in distances]
    assert [by_stamp[k][0] for k in range(60)] == [
        min(max(e.omega_rad_s, 0.0), 100.0) for e in expected
    ]
    assert len(main) == 61  # one AsmState a step, none for a repeated reading
    assert [s.omega_rad_s for s in main[:60]] == [e.omega_rad_s for e in expected]
    assert [s.noise_rad_s2 for s in main[:60]] == [e.noise for e in expected]
    assert [s.nearest_attractor for s in main[:60]] == [e.basin for e in expected]
    assert sorted(by_stamp) == [*range(60), 61]
    assert len(cmds) == first + 60 + len(resent) + 1 and graph.alive()  # no answer to the NaN


def run_node_to_exit(module: str, params: Path, env: dict) -> subprocess.CompletedProcess:
    """One node process with a parameter file, run until it exits (60 s at most)."""
    return subprocess.run(
        [sys.executable, "-m", module, "--ros-args", "--params-file", str(params)],
        env=env,
        capture_output=True,
        text=True,
        timeout=60,
        cwd=REPO,
    )


def test_bad_parameter_stops_node_naming_it(graph, tmp_path):
    params = tmp_path / "bad.yaml"
    params.write_text("hopper_asm:\n  ros__parameters:\n    sigma: -1.0\n")
    out = run_node_to_exit("hopper_asm.asm_node", params, graph.env)
    assert out.returncode == 2
    assert "parameter 'sigma'" in out.stderr and "[0, 10000]" in out.stderr
    assert "Traceback" not in out.stderr


def test_sim_node_without_its_native_step_is_one_line(graph, tmp_path):
    env = {**graph.env, PLUGIN_ENV: str(tmp_path / "absent.so")}
    out = run_node_to_exit("hopper_sim.nodes.sim_node", write_params("sim", tmp_path, {}), env)
    assert out.returncode == 2
    assert "physics_step" in out.stderr and "make setup" in out.stderr
    assert "Traceback" not in out.stderr


def test_run_demo_short_trial_exits_zero(tmp_path):
    run = tmp_path / "run"
    out = subprocess.run(
        [
            sys.executable,
            str(REPO / "run_demo.py"),
            "--duration",
            "1",
            "--bag",
            str(run),
            "--quiet",
        ],
        capture_output=True,
        text=True,
        timeout=180,
    )
    assert out.returncode == 0, out.stderr
    assert "finished" in out.stdout and "readings 21" in out.stdout
    assert (run / "params" / "hopper_sim.yaml").exists()


def test_run_demo_bad_parameter_is_one_line(tmp_path):
    out = subprocess.run(
        [sys.executable, str(REPO / "run_demo.py"), "--sigma", "-5", "--bag", str(tmp_path / "r")],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert out.returncode == 2
    assert out.stderr.strip().count("\n") == 0 and "parameter 'sigma'" in out.stderr


def test_parameters_are_described_and_read_only(graph, ros, tmp_path):
    """Every parameter of the simulator is declared with its range and description (any
    ROS tool can describe it) and refuses a change while the node runs, saying why,
    instead of reading back a value the node ignores."""
    from rclpy.parameter import Parameter
    from rclpy.parameter_client import AsyncParameterClient

    sim = start(graph, "sim", tmp_path, {"duration_s": 5.0, "startup_timeout_s": 60.0}, False)
    client = AsyncParameterClient(ros.node, contract.SIM_NODE)
    assert client.wait_for_services(timeout_sec=30.0), sim.log_tail()

    def result(future):
        wait_for(future.done, 10, "the parameter service to answer")
        return future.result()

    desc = result(client.describe_parameters(["omega_max_rad_s", "mode"])).descriptors
    assert desc[0].floating_point_range[0].to_value == 1000.0 and desc[0].read_only
    assert (
        "lockstep" in desc[1].additional_constraints
        and "realtime" in desc[1].additional_constraints
    )
    for name, value in (("omega_max_rad_s", 1000.0), ("mode", "nonsense"), ("duration_s", -5.0)):
        res = result(client.set_parameters([Parameter(name, value=value)])).results[0]
        assert not res.successful and "read-only" in res.reason, (name, res.reason)
    got = result(client.get_parameters(["omega_max_rad_s"])).values[0]
    assert got.double_value == 100.0  # what the node runs with


def test_the_simulators_topics_are_offered_with_the_contracts_qos(graph, ros, tmp_path):
    """Every topic of the simulator is offered as README's topic contract says (one QoS
    per kind, ros/qos.py); the latched ones reach a subscriber that comes late."""
    from rclpy.qos import DurabilityPolicy, ReliabilityPolicy
    from std_msgs.msg import String
    from tf2_msgs.msg import TFMessage

    start(graph, "sim", tmp_path, {"duration_s": 5.0, "startup_timeout_s": 60.0}, False)
    kinds = {contract.GOAL_DISTANCE: qos.CONTROL, contract.TRIAL_STATUS: qos.CONTROL,
             contract.ROBOT_DESCRIPTION: qos.LATCHED, contract.TF_STATIC: qos.LATCHED}  # fmt: skip
    for topic in contract.SIM_TOPICS:
        pubs = wait_for(
            lambda t=topic: ros.node.get_publishers_info_by_topic(t), 30, f"a publisher of {topic}"
        )
        want, got = kinds.get(topic, qos.STREAM), pubs[0].qos_profile
        assert got.reliability == want.reliability == ReliabilityPolicy.RELIABLE, topic
        assert got.durability == want.durability, topic
    late = {
        contract.ROBOT_DESCRIPTION: ros.collect(String, contract.ROBOT_DESCRIPTION, qos.LATCHED),
        contract.TF_STATIC: ros.collect(TFMessage, contract.TF_STATIC, qos.LATCHED),
    }
    wait_for(lambda: all(late.values()), 20, "the latched messages")
    assert "<robot name=" in late[contract.ROBOT_DESCRIPTION][0].data
    assert late[contract.TF_STATIC][0].transforms[0].child_frame_id == "motor"
    assert qos.LATCHED.durability == DurabilityPolicy.TRANSIENT_LOCAL


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM], ids=["SIGINT", "SIGTERM"])
def test_an_idle_node_stops_on_a_signal_at_once_and_cleanly(graph, ros, tmp_path, sig):
    """A controller with nothing to do waits in the executor without a timeout: the stop
    handlers (``node_main.init``) must wake that wait (in ~0.5 s here), and end the node
    with exit 0 and no traceback (Python's KeyboardInterrupt is never raised)."""
    node = start(graph, "asm", tmp_path, {}, use_sim_time=True)  # no /clock: it idles
    wait_for(lambda: contract.ASM_NODE in ros.node.get_node_names(), 30, "the ASM node up")
    node.popen.send_signal(sig)
    try:  # a wait nothing wakes never ends: the graph's stop kills it afterwards
        node.popen.wait(timeout=15)
    except subprocess.TimeoutExpired:
        pytest.fail(f"still running 15 s after the signal\n{node.log_tail()}")
    log = node.log_tail()
    assert node.popen.returncode == 0, log
    assert "Traceback" not in log and "KeyboardInterrupt" not in log, log


STOP_INSIDE_RCLPYS_LOCK = """
import os, signal, time
import rclpy
from rclpy.utilities import get_default_context
from hopper_sim.ros.node_main import init
init([])
with get_default_context()._lock:  # where Context.ok() holds it, ~once an executor round
    os.kill(os.getpid(), signal.SIGINT)
    for _ in range(10_000):  # the handler runs here, between two bytecodes
        pass
deadline = time.monotonic() + 10
while rclpy.ok() and time.monotonic() < deadline:
    time.sleep(0.01)
print("shut down" if not rclpy.ok() else "still running")
"""


def test_a_stop_signal_inside_rclpys_lock_still_shuts_the_context_down():
    """Python runs a signal handler in the main thread between two bytecodes, also inside
    one of rclpy's locks; a handler that shut the context down there waited on that lock
    for ever (the node hung until the graph's SIGKILL)."""
    out = subprocess.run(
        [sys.executable, "-c", STOP_INSIDE_RCLPYS_LOCK],
        capture_output=True, text=True, timeout=60, cwd=REPO,
    )  # fmt: skip
    assert out.returncode == 0 and out.stdout.strip() == "shut down", out.stdout + out.stderr


@pytest.mark.parametrize(
    "composition, controller",
    [("processes", "asm"), ("composed", "constant")],
)
def test_use_sim_time_is_refused_on_every_node_while_it_runs(tmp_path, composition, controller):
    """ROS's own use_sim_time cannot be switched under a running trial, on any node
    (simulator, both controllers, recorder, Foxglove bridge; as processes and composed):
    the set is refused with the reason, the node keeps the clock it started with."""
    from rclpy.parameter import Parameter
    from rclpy.parameter_client import AsyncParameterClient
    from ros_helpers import TestParticipant

    from hopper_sim.common.contract import Composition
    from hopper_sim.launch.trial_runner import TrialGraph, TrialSpec

    composed = composition == "composed"
    spec = TrialSpec(
        run_dir=tmp_path / "run",
        controller=controller,
        foxglove=not composed,  # no bridge beside a composed trial (nothing to relay)
        # real time: the trial runs at wall speed, still running while it is asked
        overrides={"sim": {"duration_s": 300.0, "mode": "realtime"}, "foxglove": {"port": 0}},
        composition=Composition(composition),
    )
    trial = TrialGraph(spec)
    ros = None
    try:
        trial.start()
        ros = TestParticipant(trial.domain_id)
        nodes = {contract.SIM_NODE: False, ROLES[controller].node_name: True}
        nodes[contract.RECORDER_NODE] = True
        if not composed:
            nodes[contract.FOXGLOVE_NODE] = True
        for name, sim_time in nodes.items():
            client = AsyncParameterClient(ros.node, name)
            assert client.wait_for_services(timeout_sec=60.0), (name, trial.graph.failed())
            future = client.set_parameters([Parameter("use_sim_time", value=not sim_time)])
            wait_for(future.done, 10, f"{name} to answer the set")
            res = future.result().results[0]
            assert not res.successful and "use_sim_time is fixed" in res.reason, (name, res)
            future = client.get_parameters(["use_sim_time"])
            wait_for(future.done, 10, f"{name} to answer the get")
            assert future.result().values[0].bool_value is sim_time, name
        assert not trial.graph.exited(), "the trial ended before every node was asked"
    finally:
        if ros is not None:
            ros.close()
        trial.stop()
