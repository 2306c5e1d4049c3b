"""Faults on the real graph: command watchdog, a node killed mid-run, isolation of two
graphs."""

from __future__ import annotations

import functools
import math
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from conftest import REPO, wait_for
from process_helpers import alive, children, finish, start_demo_trial
from ros_helpers import participant_waits, send_command

from hopper_interfaces_msgs.msg import GoalDistance, RotorCommand, RotorState, TrialStatus
from hopper_sim.analysis.trials import load_trial
from hopper_sim.common import contract
from hopper_sim.common.contract import Outcome, Status
from hopper_sim.common.ros_time import stamp_ns
from hopper_sim.launch.trial_runner import TrialGraph, TrialSpec
from hopper_sim.recording.bag_reader import read_bag
from hopper_sim.recording.bag_recover import recover
from hopper_sim.ros import qos

TIMEOUT_S = 0.5
PERIOD_S = 0.05
STOP_LINE = re.compile(r"no rotor command for ([0-9.]+) s \(limit ")


def test_watchdog_stops_the_rotor_and_resumes(graph, ros, tmp_path):
    """Real-time mode: SIGSTOP of the controller -> rotor 0 and PHASE_COMMAND_TIMEOUT, never
    before the limit; SIGCONT -> commands resume; SIGKILL -> stopped again.

    The command's age at the stop is the simulator's own measure (its log line): from the
    wall time it took the newest command to the check that stopped the rotor, so it is
    above the limit whatever the load. How soon after the limit the check comes (the next
    period) is pinned with a fake clock in the trial loop's unit test; here the wall clock
    only bounds the whole thing loosely, since stamps and this process's own clock both
    carry the load's scheduling delays (the controller's stamps are its reading's time)."""
    from test_graph import start

    rotor = ros.collect(RotorState, contract.ROTOR_STATE, qos.STREAM)
    status = ros.collect(TrialStatus, contract.TRIAL_STATUS, qos.CONTROL)
    ctl = start(graph, "constant", tmp_path, {"omega_rad_s": 33.0}, True)
    sim = start(
        graph,
        "sim",
        tmp_path,
        {
            "mode": "realtime",
            "duration_s": 60.0,
            "command_timeout_s": TIMEOUT_S,
            **participant_waits(contract.ROTOR_STATE, contract.TRIAL_STATUS),
        },
        False,
    )
    wait_for(lambda: any(r.commanded_omega_rad_s == 33.0 for r in rotor), 60, "the rotor at 33")

    def stopped_after(n_before):
        zeros = [r for r in rotor[n_before:] if r.commanded_omega_rad_s == 0.0]
        return zeros[0] if zeros else None

    def stop_ages_s() -> list[float]:
        return [float(a) for a in STOP_LINE.findall(sim.log_path.read_text())]

    for how in ("SIGSTOP", "SIGKILL"):
        n, n_status = len(rotor), len(status)  # this round's reports, not the previous one's
        n_lines = len(stop_ages_s())
        t_kill = time.monotonic()
        os.kill(ctl.pid, getattr(signal, how))
        wait_for(lambda n=n: stopped_after(n), 10, f"the rotor stopped after {how}")
        assert time.monotonic() - t_kill < 5.0, how
        wait_for(lambda k=n_lines: stop_ages_s()[k:], 5, f"the simulator's stop line ({how})")
        # every stop the simulator made, at start-up too, came after the limit; the line
        # prints the age to the millisecond, so an age just above the limit reads as the
        # limit itself ("0.500"), while one a millisecond short of it reads below it
        assert all(age >= TIMEOUT_S for age in stop_ages_s()), (how, stop_ages_s())
        wait_for(
            lambda n_status=n_status: any(
                s.phase == TrialStatus.PHASE_COMMAND_TIMEOUT for s in status[n_status:]
            ),
            5,
            "PHASE_COMMAND_TIMEOUT",
        )
        if how == "SIGSTOP":
            n = len(rotor)
            os.kill(ctl.pid, signal.SIGCONT)
            wait_for(
                lambda n=n: any(r.commanded_omega_rad_s == 33.0 for r in rotor[n:]),
                10,
                "commands to resume",
            )


def test_lockstep_waits_for_a_stopped_controller_and_says_so(graph, ros, tmp_path):
    """Lockstep: a SIGSTOPped controller freezes sim time (no new reading), the simulator
    reports PHASE_WAITING about once a second and logs it; SIGCONT resumes the trial."""
    from test_graph import start

    goal = ros.collect(GoalDistance, contract.GOAL_DISTANCE, qos.CONTROL)
    status = ros.collect(TrialStatus, contract.TRIAL_STATUS, qos.CONTROL)
    ctl = start(graph, "constant", tmp_path, {"omega_rad_s": 30.0}, True)
    sim = start(
        graph,
        "sim",
        tmp_path,
        {
            "duration_s": 60.0,
            **participant_waits(contract.GOAL_DISTANCE),
        },
        True,
    )
    wait_for(lambda: len(goal) > 20, 60, "the trial to run")
    os.kill(ctl.pid, signal.SIGSTOP)
    try:
        n_status = len(status)
        waiting = wait_for(
            lambda: [s for s in status[n_status:] if s.phase == TrialStatus.PHASE_WAITING][2:],
            10,
            "three PHASE_WAITING reports",
        )
        t_waits = [w.header.stamp for w in waiting]
        frozen = max(stamp_ns(g.header.stamp) for g in goal)
        # Sim time stands still while it waits: every waiting report and every reading
        # since (re-sent ones) carry the same stamp.
        assert {stamp_ns(t) for t in t_waits} == {frozen}
        assert "lockstep: waiting" in sim.log_path.read_text()
    finally:
        os.kill(ctl.pid, signal.SIGCONT)
    wait_for(lambda: max(stamp_ns(g.header.stamp) for g in goal) > frozen, 10, "the trial to go on")
    assert not graph.failed()


@pytest.mark.parametrize("victim", ["sim", "asm", "recorder"])
def test_a_killed_node_ends_the_trial_not_the_data(tmp_path, victim):
    run = tmp_path / "run"
    demo = start_demo_trial(run)
    module = {"sim": "sim_node", "asm": "asm_node", "recorder": "recorder_node"}[victim]
    kids = children(demo.pid)
    pid = next(c for c in kids if module in Path(f"/proc/{c}/cmdline").read_text())
    bag = run / "run_0.mcap"
    wait_for(lambda: bag.exists() and bag.stat().st_size > 20_000, 60, "a flushed chunk")
    os.kill(pid, signal.SIGKILL)
    _out, err = finish(demo)
    assert demo.returncode == 1
    assert f"node '{victim}' failed" in err and "Traceback" not in err
    assert not [k for k in kids if alive(k)]
    if victim == "recorder":
        recover(run, tmp_path / "recovered")
        run = tmp_path / "recovered"
    trial = load_trial(run)
    assert trial.report.complete and trial.metrics.readings > 0


def test_two_graphs_at_once_see_nothing_of_each_other(tmp_path):
    trials = [
        TrialGraph(
            TrialSpec(
                run_dir=tmp_path / f"g{w}",
                controller="constant",
                overrides={"sim": {"duration_s": 3.0}, "constant": {"omega_rad_s": w}},
            )
        )
        for w in (21.0, 44.0)
    ]
    assert trials[0].domain_id != trials[1].domain_id
    try:
        for t in trials:
            t.start()
        assert [t.wait() for t in trials] == [Outcome(Status.FINISHED)] * 2
    finally:
        for t in trials:
            t.stop()
    from rclpy.serialization import deserialize_message

    for t, w in zip(trials, (21.0, 44.0), strict=True):
        omegas = {
            deserialize_message(m.data, RotorCommand).omega_rad_s
            for m in read_bag(t.spec.run_dir)
            if m.topic.name == contract.ROTOR_COMMAND
        }
        assert omegas == {w}
        goal = [m for m in read_bag(t.spec.run_dir) if m.topic.name == contract.GOAL_DISTANCE]
        assert len(goal) == 61  # one graph's readings, not two


def test_run_demo_reports_a_bad_model_file_in_one_line(tmp_path):
    bad = tmp_path / "robot.yaml"
    bad.write_text(
        (REPO / "hopper_sim" / "config" / "robot.yaml")
        .read_text()
        .replace("l_o_m: 0.160", "l_o_m: -1.0")
    )
    params = tmp_path / "p.yaml"
    params.write_text(f"sim:\n  model_file: {bad}\n")
    out = subprocess.run(
        [
            sys.executable,
            str(REPO / "run_demo.py"),
            "--params",
            str(params),
            "--bag",
            str(tmp_path / "r"),
            "--duration",
            "1",
        ],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert out.returncode == 2
    assert out.stderr.strip().count("\n") == 0, out.stderr
    assert "parameter 'l_o_m'" in out.stderr and "Traceback" not in out.stderr
    assert not (tmp_path / "r" / "logs").exists()  # nothing was started


@pytest.mark.parametrize("composition", ["processes", "composed"])
def test_sigkill_of_run_demo_leaves_no_node_and_frees_the_domain_only_after(tmp_path, composition):
    """run_demo killed with SIGKILL: its nodes see their parent's pipe close and stop
    themselves, and the domain is free again once they are gone (a new graph may take it:
    no old node is left to answer it or to record into the old bag). Idle they are gone in
    0.23-0.63 s; the deadline is 10 s, since inside the suite on two loaded cores one
    stop took over 2 s: the test is for a node that does not stop, not for its speed."""
    from hopper_sim.launch.graph import DomainLease

    run = tmp_path / "run"
    demo = start_demo_trial(run, composition=composition)
    nodes = children(demo.pid)
    domain = int(
        next(line for line in demo_env(nodes) if line.startswith("ROS_DOMAIN_ID=")).split("=")[1]
    )
    os.kill(demo.pid, signal.SIGKILL)
    demo.wait()
    wait_for(lambda: not any(alive(p) for p in nodes), 10.0, "every node to stop")

    def domain_free() -> bool:
        try:
            DomainLease(domain).release()
            return True
        except RuntimeError:
            return False

    wait_for(domain_free, 2.0, "the domain to be free again")  # no child holds it any more


def demo_env(pids) -> list[str]:
    """The environment of one of ``pids`` (the graph's nodes share it)."""
    for pid in pids:
        try:
            return Path(f"/proc/{pid}/environ").read_bytes().decode().split("\0")
        except OSError:
            continue
    return []


def test_lockstep_ends_a_trial_whose_every_command_is_rejected(graph, ros, tmp_path):
    """A controller the simulator refuses (omega 500 against [0, 100]) answers every
    reading and every re-send with the same rejected command: after three such re-sends
    the simulator ends the trial, PHASE_FAILED with the reason, exit code 4; sim time
    never advanced and nothing was applied."""
    from test_graph import start

    status = ros.collect(TrialStatus, contract.TRIAL_STATUS, qos.CONTROL)
    rotor = ros.collect(RotorState, contract.ROTOR_STATE, qos.STREAM)
    start(graph, "constant", tmp_path, {"omega_rad_s": 500.0}, True)
    sim = start(
        graph,
        "sim",
        tmp_path,
        {"duration_s": 60.0, **participant_waits(contract.TRIAL_STATUS, contract.ROTOR_STATE)},
        True,
    )
    wait_for(lambda: sim.returncode() is not None, 30, "the simulator to give up")
    assert sim.returncode() == 4, sim.log_tail()
    wait_for(lambda: any(s.phase == TrialStatus.PHASE_FAILED for s in status), 5, "FAILED")
    failed = next(s for s in status if s.phase == TrialStatus.PHASE_FAILED)
    assert "was rejected" in failed.reason and "out_of_range" in failed.reason
    assert failed.sim_time_s == 0.0 and failed.commands_applied == 0
    assert failed.rejected_out_of_range >= 3  # the first answer and those to two re-sends
    assert all(r.commanded_omega_rad_s == 0.0 for r in rotor)


@pytest.fixture
def tiny_disk(tmp_path):
    """A 512 KiB tmpfs (the tests run as root, as CI does): a disk that fills up, after a
    few of the recorder's flushes (a composed trial runs ~20x real time: 0.2 s of wall
    time between two flushes is ~4 s of every stream, ~100-150 KB of chunk; on 256 KiB the
    first flush could already fill it, leaving nothing to recover)."""
    mnt = tmp_path / "tiny"
    mnt.mkdir()
    subprocess.run(["mount", "-t", "tmpfs", "-o", "size=512k", "tmpfs", str(mnt)], check=True)
    try:
        yield mnt
    finally:
        subprocess.run(["umount", "-l", str(mnt)], check=False)


def test_a_full_disk_is_one_line_and_the_bag_recovers_with_its_custom_data(
    graph, tmp_path, tiny_disk
):
    """The recorder's disk fills up mid-trial: one line saying so (exit 5, no traceback);
    `hopper-bag recover` onto the same full disk: one line, exit 2, nothing left behind;
    elsewhere: the flushed part of the bag, with the run's custom data."""
    from test_graph import start

    bag = tiny_disk / "bag"
    start(graph, "constant", tmp_path, {"omega_rad_s": 42.5}, True)
    rec_params = {"bag_path": str(bag), "custom_data": ["sigma=150.0", "seed=7"]}
    rec = start(graph, "recorder", tmp_path, {**rec_params, "flush_period_s": 0.2}, True)
    waits = {"wait_for_nodes": [contract.RECORDER_NODE], "wait_for_topics": ["*"]}
    start(graph, "sim", tmp_path, {"duration_s": 120.0, **waits}, False)
    wait_for(lambda: rec.returncode() is not None, 120, "the recorder to stop on the full disk")
    log = rec.log_path.read_text()
    assert rec.returncode() == 5, log[-2000:]
    said = [line for line in log.splitlines() if "disk full while recording" in line]
    assert len(said) == 1 and "hopper-bag recover" in said[0] and "Traceback" not in log
    cli = [sys.executable, "-m", "hopper_sim.recording.bag", "recover", str(bag)]
    full = subprocess.run([*cli, "--out", str(tiny_disk / "again")], capture_output=True, text=True)
    assert full.returncode == 2 and "disk full while recovering" in full.stderr, full.stderr
    assert len(full.stderr.strip().splitlines()) == 1 and not (tiny_disk / "again").exists()
    out = tmp_path / "recovered"
    ok = subprocess.run([*cli, "--out", str(out)], capture_output=True, text=True)
    assert ok.returncode == 0, ok.stderr
    trial = load_trial(out)
    assert trial.custom == {"sigma": "150.0", "seed": "7"} and trial.report.complete
    assert trial.metrics.readings > 10


def test_a_full_disk_ends_a_composed_trial_in_one_line(graph, tmp_path, tiny_disk):
    """Composed, the recorder's full disk ends the whole trial at once (the simulator is in
    its process): exit 5, the recorder's one line, no traceback; the trial stopped long
    before its 600 s, and the flushed part of the bag recovers."""
    from hopper_sim.launch.trial_runner import write_params

    bag = tiny_disk / "bag"
    files = {
        "sim": write_params("sim", tmp_path, {"duration_s": 600.0}),
        "constant": write_params("constant", tmp_path, {"omega_rad_s": 42.5}),
        "recorder": write_params(
            "recorder", tmp_path, {"bag_path": str(bag), "flush_period_s": 0.1}
        ),
    }
    args = ["--nodes", ",".join(files), "--ros-args"]
    for path in files.values():
        args += ["--params-file", str(path)]
    for node in (contract.CONSTANT_NODE, contract.RECORDER_NODE):
        args += ["-p", f"{node}:use_sim_time:=true"]
    proc = graph.start_module(contract.COMPOSED_PROCESS, contract.COMPOSED_MODULE, args)
    wait_for(lambda: proc.returncode() is not None, 120, "the composed trial to stop")
    log = proc.log_path.read_text()
    assert proc.returncode() == 5, log[-2000:]
    said = [line for line in log.splitlines() if "disk full while recording" in line]
    assert len(said) == 1 and "hopper-bag recover" in said[0] and "Traceback" not in log
    assert "took nothing past" not in log  # not held for a recorder that has stopped
    over = re.search(r"trial over: failed: the recorder could not write the bag", log)
    assert over, log[-2000:]
    out = tmp_path / "recovered"
    cli = [sys.executable, "-m", "hopper_sim.recording.bag", "recover", str(bag), "--out", str(out)]
    assert subprocess.run(cli, capture_output=True, text=True).returncode == 0
    trial = load_trial(out)
    assert trial.report.complete and 10 < trial.metrics.readings < 600 / 0.05


def stranger(ros, omega: float = 99.0):
    """A stranger on the domain: answers every reading with the reading's own stamp (what
    the lockstep simulator waits for) and omega 99, under its own name."""
    pub = ros.publisher(RotorCommand, contract.ROTOR_COMMAND, qos.CONTROL)

    def answer(reading):
        cmd = RotorCommand(omega_rad_s=omega, controller="stranger")
        cmd.header.stamp = reading.header.stamp
        pub.publish(cmd)

    ros.node.create_subscription(GoalDistance, contract.GOAL_DISTANCE, answer, qos.CONTROL)
    return pub


@pytest.mark.parametrize("mode", ["lockstep", "realtime"])
def test_a_stranger_never_drives_the_rotor_and_is_reported(graph, ros, tmp_path, mode):
    """The graph's controller (constant, 30 rad/s) and a stranger answering every reading
    (omega 99, and in real time a burst of fresh stamps too): no command of the stranger
    is ever applied, each is counted in TrialStatus.rejected_foreign. The trial is long
    and is stopped once the count is reached: a count expected by the trial's end would
    depend on when the stranger's publisher matched and how fast this process answers."""
    from test_graph import start

    status = ros.collect(TrialStatus, contract.TRIAL_STATUS, qos.CONTROL)
    rotor = ros.collect(RotorState, contract.ROTOR_STATE, qos.STREAM)
    pub = stranger(ros)
    sim_p = {"duration_s": 3600.0, "mode": mode, "controller_node": contract.CONSTANT_NODE}
    waits = participant_waits(contract.GOAL_DISTANCE, contract.ROTOR_STATE, contract.TRIAL_STATUS)
    sim = start(graph, "sim", tmp_path, {**sim_p, **waits}, False)
    if mode == "lockstep":  # the stranger is there first: the simulator waits for its own
        ros.wait_matched(pub)
        waiting = f"waiting for '{contract.CONSTANT_NODE}' publishing {contract.ROTOR_COMMAND}"
        wait_for(lambda: waiting in sim.log_path.read_text(), 30, "the wait for the controller")
    start(graph, "constant", tmp_path, {"omega_rad_s": 30.0}, mode == "lockstep")
    wanted = 40 if mode == "lockstep" else 100

    def counted() -> bool:  # and the controller's omega on the rotor (a volatile topic)
        assert sim.returncode() is None, sim.log_tail()  # the trial outlasts the wait
        driven = any(r.commanded_omega_rad_s == 30.0 for r in list(rotor))
        return driven and max((s.rejected_foreign for s in list(status)), default=0) >= wanted

    if mode == "realtime":  # also a flood of fresh stamps, newer than any the controller sends
        wait_for(lambda: rotor, 30, "the trial to start")
        deadline = time.monotonic() + 30.0
        while not counted() and time.monotonic() < deadline:
            cmd = RotorCommand(omega_rad_s=99.0, controller="stranger")
            cmd.header.stamp.sec = 10**6
            pub.publish(cmd)
            time.sleep(0.001)
    wait_for(counted, 60, f"30 rad/s on the rotor and {wanted} stranger's commands counted")
    assert graph.stop_node(sim) == 0, sim.log_tail()
    assert {r.commanded_omega_rad_s for r in rotor} <= {0.0, 30.0}
    assert "rejected rotor command (foreign" in sim.log_path.read_text()


def test_bad_commands_at_the_simulator_node_are_never_applied_and_are_counted(graph, ros, tmp_path):
    """A lockstep simulator with no controller; the test sends NaN, +-inf, -1, 150 and a
    wrong stamp for step 0, then valid commands: no bad value ever reaches the rotor,
    sim time waits for the valid one, and the counts in TrialStatus are exact."""
    from test_graph import start

    steps = 4
    status = ros.collect(TrialStatus, contract.TRIAL_STATUS, qos.CONTROL)
    rotor = ros.collect(RotorState, contract.ROTOR_STATE, qos.STREAM)
    goals = ros.collect(GoalDistance, contract.GOAL_DISTANCE, qos.CONTROL)
    pub = ros.publisher(RotorCommand, contract.ROTOR_COMMAND, qos.CONTROL)
    sim = start(
        graph,
        "sim",
        tmp_path,
        {
            "duration_s": steps * PERIOD_S,
            **participant_waits(
                contract.TRIAL_STATUS, contract.ROTOR_STATE, contract.GOAL_DISTANCE
            ),
        },  # fmt: skip
        True,
    )
    ros.wait_matched(pub)

    send = functools.partial(send_command, pub)  # (omega rad/s, stamp ns)
    wait_for(lambda: goals, 30, "the first reading")
    for bad in (math.nan, math.inf, -math.inf, -1.0, 150.0):
        send(bad, 0)
    send(30.0, 12_345)  # a valid value for a step that does not exist
    wait_for(
        lambda: status and status[-1].rejected_stale == 1 or sim.returncode() is not None,
        5.0,  # counts go out with the re-sent reading, once a second
        "the wrong stamp to be counted",
        poll_s=0.005,
    )
    last = status[-1]
    assert (last.rejected_non_finite, last.rejected_out_of_range, last.rejected_stale) == (3, 2, 1)
    assert last.commands_applied == 0 and all(stamp_ns(g.header.stamp) == 0 for g in goals)
    answered = set()
    while sim.returncode() is None:
        pending = {stamp_ns(g.header.stamp) for g in list(goals)} - answered
        for stamp in sorted(pending):
            send(30.0, stamp)
            answered.add(stamp)
        time.sleep(0.005)
    assert sim.returncode() == 0, sim.log_tail()
    final = wait_for(lambda: [s for s in status if s.phase == TrialStatus.PHASE_FINISHED], 5, "end")
    end = final[-1]
    assert end.commands_applied == steps and end.sim_time_s == pytest.approx(steps * PERIOD_S)
    assert (end.rejected_non_finite, end.rejected_out_of_range, end.rejected_stale) == (3, 2, 1)
    assert {r.commanded_omega_rad_s for r in rotor} <= {0.0, 30.0}


def test_run_demo_with_an_outside_controller_and_no_recorder(tmp_path):
    """``--controller none --no-record``: run_demo starts the simulator only and prints
    the domain; the outside example (messages only) drives the trial to its end; nothing
    is recorded, the parameters and logs are kept."""
    import re

    from process_helpers import DEMO

    run = tmp_path / "run"
    demo = subprocess.Popen(
        [*DEMO, "--controller", "none", "--no-record", "--duration", "1", "--bag", str(run),
         "--quiet"],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
    )  # fmt: skip
    outside = None
    try:
        line = wait_for(lambda: demo.stdout.readline(), 60, "run_demo's first line")
        domain = re.search(r"ROS_DOMAIN_ID=(\d+)", line).group(1)
        env = {**os.environ, "ROS_DOMAIN_ID": domain, "ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST"}
        outside = subprocess.Popen(
            [sys.executable, str(REPO / "hopper_asm" / "examples" / "outside_controller.py")],
            env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
        )  # fmt: skip
        out, err = finish(demo, timeout_s=120)
    finally:
        if demo.poll() is None:
            finish(demo, timeout_s=0)
        if outside is not None:
            outside.send_signal(signal.SIGINT)
            try:
                outside.wait(timeout=30)
            except subprocess.TimeoutExpired:
                outside.kill()  # nothing left running, then the failure
                outside.wait()
                pytest.fail("the outside controller did not stop within 30 s of SIGINT")
    assert outside.returncode == 0, outside.stderr.read()
    assert demo.returncode == 0, err
    assert "commands applied 20; rejected: non-finite 0, out of range 0, stale 0" in out
    assert "readings 21," in out  # the monitor's live metrics (no bag to read)
    assert not list(run.glob("*.mcap")) and not (run / "metadata.yaml").exists()
    assert (run / "params" / f"{contract.SIM_NODE}.yaml").exists()
    assert sorted(p.name for p in (run / "logs").glob("*.log")) == ["sim.log"]


def test_bad_commands_in_real_time_mode_are_never_applied_and_are_counted(graph, ros, tmp_path):
    """Real time: the simulator holds the newest valid command; NaN, +-inf, -1, 150 and a
    command older than the newest applied are refused and counted, the rotor never shows
    them."""
    from test_graph import start

    status = ros.collect(TrialStatus, contract.TRIAL_STATUS, qos.CONTROL)
    rotor = ros.collect(RotorState, contract.ROTOR_STATE, qos.STREAM)
    pub = ros.publisher(RotorCommand, contract.ROTOR_COMMAND, qos.CONTROL)
    sim = start(
        graph,
        "sim",
        tmp_path,
        {
            "mode": "realtime",
            "duration_s": 3.0,
            "command_timeout_s": 5.0,
            **participant_waits(contract.TRIAL_STATUS, contract.ROTOR_STATE),
        },  # fmt: skip
        False,
    )
    ros.wait_matched(pub)

    send = functools.partial(send_command, pub)  # (omega rad/s, stamp ns)
    wait_for(lambda: status, 30, "the trial to start")
    send(30.0, 2_000_000_000)  # applied: the newest command
    for bad in (math.nan, math.inf, -math.inf, -1.0, 150.0):
        send(bad, 2_100_000_000)
    send(20.0, 1_000_000_000)  # valid, but older than the one applied
    wait_for(lambda: sim.returncode() is not None, 30, "the trial to end")
    assert sim.returncode() == 0, sim.log_tail()
    end = wait_for(lambda: [s for s in status if s.phase == TrialStatus.PHASE_FINISHED], 5, "end")
    last = end[-1]
    assert last.commands_applied == 1
    assert (last.rejected_non_finite, last.rejected_out_of_range, last.rejected_stale) == (3, 2, 1)
    assert {r.commanded_omega_rad_s for r in rotor} <= {0.0, 30.0}
    assert any(r.commanded_omega_rad_s == 30.0 for r in rotor)


def test_a_lockstep_trial_is_held_for_a_recorder_behind_it(graph, ros, tmp_path):
    """The test plays a slow recorder: it publishes TrialMetrics stamped with each reading
    only 0.1 s of wall time after the reading came. With recorder_max_lag_s = 0.1 s (two
    control periods) the simulator must never publish a reading more than that ahead of
    the metrics, hold the trial for it (recorder_wait_s), and still finish."""
    import threading

    from test_graph import start

    from hopper_interfaces_msgs.msg import TrialMetrics

    lag_s, delay_s, duration_s = 0.1, 0.1, 3.0
    metrics_pub = ros.publisher(TrialMetrics, contract.TRIAL_METRICS, qos.STREAM)
    published = [-1]  # stamp of the newest metrics sent, ns
    ahead_ns = []  # per reading: how far it was ahead of the metrics sent before it

    def send(stamp):
        m = TrialMetrics()
        m.header.stamp = stamp
        metrics_pub.publish(m)
        published[0] = max(published[0], stamp_ns(stamp))

    def on_goal(msg):
        ahead_ns.append(stamp_ns(msg.header.stamp) - published[0])
        threading.Timer(delay_s, send, args=(msg.header.stamp,)).start()

    ros.node.create_subscription(GoalDistance, contract.GOAL_DISTANCE, on_goal, qos.CONTROL)
    start(graph, "constant", tmp_path, {"omega_rad_s": 30.0}, True)
    timing = tmp_path / "timing.yaml"
    sim_p = {
        "duration_s": duration_s,
        "recorder_max_lag_s": lag_s,
        "timing_file": str(timing),
        **participant_waits(contract.GOAL_DISTANCE),
    }
    sim = start(graph, "sim", tmp_path, sim_p, False)
    wait_for(lambda: sim.returncode() is not None, 120, "the trial to end")
    assert sim.returncode() == 0, sim.log_tail()
    import yaml

    report = yaml.safe_load(timing.read_text())
    periods = round(duration_s / 0.05)
    assert len(ahead_ns) >= periods
    # the metrics of reading k - 2 have come before reading k goes out
    assert max(ahead_ns[3:]) <= round(lag_s * 1e9) + 50_000_000
    assert report["recorder_wait_s"] >= 0.5 * delay_s * (periods - 2) / 2


LOST_WAKE_UP = """
import threading
import rclpy
from rclpy.executors import ExternalShutdownException
from hopper_sim.ros.node_main import spin
rclpy.init()
node = rclpy.create_node("lost_wake_up")
rclpy.get_global_executor()._context._callbacks.clear()  # nothing wakes the executor
threading.Timer(0.3, rclpy.shutdown).start()
try:
    spin(node)
except ExternalShutdownException:  # what run_node takes as a clean stop
    pass
print("returned", flush=True)
"""


def test_a_nodes_spin_ends_when_its_stop_loses_the_wake_up(graph):
    """The nodes' spin (``node_main.spin``) ends on a shut-down context even when nothing
    wakes its wait: the shutdown's wake-up is taken away before the context is shut down.
    rclpy.spin's untimed wait would not return at all; a bounded one returns within it."""
    from hopper_sim.launch.graph import ros_env

    proc = subprocess.Popen(
        [sys.executable, "-c", LOST_WAKE_UP],
        stdout=subprocess.PIPE,
        text=True,
        env=ros_env(graph.domain_id),
    )
    try:
        out, _ = proc.communicate(timeout=30)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert proc.returncode == 0 and "returned" in out
