"""A controller on another machine: ``hopper-demo --controller none --discovery subnet
--domain-id N`` on one "host", ``hopper_asm/examples/outside_controller.py`` on another,
each with an environment that shares nothing (``env -i``).

The two hosts are two network namespaces joined by a veth pair on a private /30 that
exists only inside them (multicast routed onto the link, as on a LAN); the controller's
side uses Fast DDS's UDPv4 transport only, as a machine that shares no ``/dev/shm`` with
the simulator must, so every message crosses the veth link. Without the rights for
``ip netns`` the two run as plain processes on the loopback, subnet discovery still.
"""

from __future__ import annotations

import contextlib
import os
import re
import signal
import subprocess
import sys
from dataclasses import dataclass, field
from pathlib import Path

import pytest
from conftest import REPO, wait_for
from process_helpers import DEMO, exit_codes, finish

from hopper_interfaces_msgs.msg import RotorCommand, RotorState, TrialStatus
from hopper_sim.common import contract
from hopper_sim.common.ros_time import stamp_ns
from hopper_sim.launch.graph import DomainLease
from hopper_sim.recording.bag_reader import read_bag

CONTROLLER = REPO / "hopper_asm" / "examples" / "outside_controller.py"
SUBNET = ("10.213.7.1", "10.213.7.2")  # a /30 of its own, inside the namespaces only


@dataclass
class Hosts:
    """Where each side runs: a command prefix per side, and the link between them."""

    sim: list[str] = field(default_factory=list)
    controller: list[str] = field(default_factory=list)
    link_down: list[str] | None = None  # the command that cuts the link, if there is one
    why_not: str = ""  # why the two sides share a host (no network namespaces)


def _ip(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run(["ip", *args], capture_output=True, text=True, timeout=10)


@pytest.fixture
def hosts():
    """Two network namespaces joined by a veth pair, removed afterwards; or the
    loopback, with the reason, where namespaces cannot be made."""
    tag = f"{os.getpid() % 100000}"
    ns, veth = (f"hopsim{tag}", f"hopctl{tag}"), (f"vs{tag}", f"vc{tag}")
    made = _ip("netns", "add", ns[0])
    if made.returncode != 0:
        yield Hosts(why_not=f"ip netns: {made.stderr.strip() or made.returncode}")
        return
    try:
        steps = [("netns", "add", ns[1]), ("link", "add", veth[0], "type", "veth", "peer",
                 "name", veth[1])]  # fmt: skip
        for i in (0, 1):
            steps += [
                ("link", "set", veth[i], "netns", ns[i]),
                ("-n", ns[i], "addr", "add", f"{SUBNET[i]}/30", "dev", veth[i]),
                ("-n", ns[i], "link", "set", "lo", "up"),
                ("-n", ns[i], "link", "set", veth[i], "up"),
                ("-n", ns[i], "route", "add", "224.0.0.0/4", "dev", veth[i]),  # multicast
            ]
        for step in steps:
            r = _ip(*step)
            assert r.returncode == 0, f"ip {' '.join(step)}: {r.stderr}"
        yield Hosts(
            sim=["ip", "netns", "exec", ns[0]],
            controller=["ip", "netns", "exec", ns[1]],
            link_down=["ip", "-n", ns[1], "link", "set", veth[1], "down"],
        )
    finally:
        for name in ns:  # the veth pair goes with its namespaces
            _ip("netns", "del", name)


def bare_env(**extra: str) -> list[str]:
    """``env -i`` with only what a process needs: nothing of this shell's ROS setup."""
    keep = {
        "PATH": "/usr/bin:/bin",
        "HOME": os.environ.get("HOME", "/root"),
        "PYTHONPATH": str(REPO),
        **extra,
    }
    return ["env", "-i", *(f"{k}={v}" for k, v in keep.items())]


def free_domain() -> int:
    lease = DomainLease()  # a domain no other graph of this host holds (then let go)
    domain = lease.domain_id
    lease.release()
    return domain


def start_remote_trial(hosts: Hosts, run: Path, *args: str):
    """hopper-demo on the simulator's side, waiting for an outside controller; returns
    it and the first lines it printed (they tell what to run on the other side)."""
    domain = free_domain()
    demo = subprocess.Popen(
        [*hosts.sim, *bare_env(), *DEMO, "--controller", "none", "--discovery", "subnet",
         "--domain-id", str(domain), "--bag", str(run), "--quiet", *args],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
    )  # fmt: skip
    lines = []
    try:
        said = "no controller started"  # then the line of the environment and command
        wait_for(lambda: lines.append(demo.stdout.readline()) or said in lines[-1] or
                 not lines[-1], 60, "hopper-demo's line on what to run")  # fmt: skip
        assert said in lines[-1], "".join(lines) + demo.stderr.read()
        lines.append(demo.stdout.readline())
    except BaseException:
        end(demo)
        raise
    return demo, domain, "".join(lines)


def start_controller(hosts: Hosts, said: str) -> subprocess.Popen:
    """The example controller, on the other side, with the environment hopper-demo
    told of (its line, parsed) and nothing else."""
    command = next(line for line in said.splitlines() if str(CONTROLLER) in line)
    told = dict(re.findall(r"\b(ROS_[A-Z_]+)=(\S+)", command))
    return subprocess.Popen(
        [*hosts.controller, *bare_env(**told, FASTDDS_BUILTIN_TRANSPORTS="UDPv4"),
         sys.executable, str(CONTROLLER)],
        stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True,
    )  # fmt: skip


def end(demo: subprocess.Popen) -> None:
    """hopper-demo and every process it started killed, if it still runs (a failure)."""
    if demo.poll() is None:
        with contextlib.suppress(subprocess.TimeoutExpired):
            finish(demo, 0)


def stop(proc: subprocess.Popen | None) -> None:
    """SIGINT, then SIGKILL after 30 s: by pid (``ip netns exec`` and ``env`` exec)."""
    if proc is None or proc.poll() is not None:
        return
    proc.send_signal(signal.SIGINT)
    try:
        proc.wait(timeout=30)
    except subprocess.TimeoutExpired:
        proc.kill()
        proc.wait()


def messages(run: Path, topic: str, kind):
    from rclpy.serialization import deserialize_message

    return [deserialize_message(m.data, kind) for m in read_bag(run) if m.topic.name == topic]


def test_a_controller_on_another_host_drives_a_trial_to_its_end(hosts, tmp_path):
    """Lockstep, 2 s: every reading answered across the link by the remote controller;
    the printed line names the domain, the discovery and the command to run."""
    if hosts.why_not:
        print(f"no network namespaces ({hosts.why_not}): two processes on the loopback")
    run = tmp_path / "run"
    demo, domain, said = start_remote_trial(hosts, run, "--duration", "2")
    ctl = None
    try:
        assert f"ROS_DOMAIN_ID={domain}, --domain-id; discovery subnet" in said, said
        assert f"ROS_DOMAIN_ID={domain} ROS_AUTOMATIC_DISCOVERY_RANGE=SUBNET" in said, said
        assert str(CONTROLLER) in said, said
        ctl = start_controller(hosts, said)
        out, err = finish(demo, timeout_s=120)
    finally:
        end(demo)
        stop(ctl)
    assert demo.returncode == 0, out + err
    assert set(exit_codes(out).values()) == {0}, out
    assert "commands applied 40; rejected: non-finite 0, out of range 0, stale 0" in out, out
    commands = messages(run, contract.ROTOR_COMMAND, RotorCommand)
    assert {c.controller for c in commands} == {"outside_controller"}
    # every applied period's reading answered from the other side (the answer to the
    # last reading, at the end, may or may not be recorded: the trial is over by then)
    answered = {stamp_ns(c.header.stamp) for c in commands}
    assert {k * 50_000_000 for k in range(40)} <= answered, sorted(answered)
    assert ctl.returncode == 0, ctl.stderr.read()


def test_the_watchdog_stops_the_rotor_when_the_remote_controller_goes_silent(hosts, tmp_path):
    """Real time: the link to the controller's host cut mid-trial (or, on one host, the
    controller killed): the rotor is stopped after command_timeout_s, the bag records
    PHASE_COMMAND_TIMEOUT and a stopped rotor, and the trial still ends normally."""
    run = tmp_path / "run"
    demo, _domain, said = start_remote_trial(hosts, run, "--realtime", "--duration", "8")
    ctl = None
    sim_log = run / "logs" / "sim.log"
    try:
        ctl = start_controller(hosts, said)
        wait_for(lambda: sim_log.exists() and "pinned" in sim_log.read_text(), 60,
                 "the remote controller pinned")  # fmt: skip
        stops = sim_log.read_text().count("no rotor command for")  # at start-up, if any
        if hosts.link_down:
            cut = subprocess.run(hosts.link_down, capture_output=True, text=True, timeout=10)
            assert cut.returncode == 0, cut.stderr
        else:
            ctl.kill()
        wait_for(lambda: sim_log.read_text().count("no rotor command for") > stops, 10,
                 "the watchdog's stop")  # fmt: skip
        out, err = finish(demo, timeout_s=60)
    finally:
        end(demo)
        stop(ctl)
    assert demo.returncode == 0, out + err
    phases = [s.phase for s in messages(run, contract.TRIAL_STATUS, TrialStatus)]
    assert TrialStatus.PHASE_COMMAND_TIMEOUT in phases, phases
    rotor = messages(run, contract.ROTOR_STATE, RotorState)
    applied = [r.commanded_omega_rad_s for r in rotor]
    assert any(w > 0 for w in applied), "no remote command was ever applied"
    assert applied[-1] == 0.0, applied[-20:]  # stopped, and never driven again
