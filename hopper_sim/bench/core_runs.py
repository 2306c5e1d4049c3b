"""The bench's runs of the bare physics core and its reading of the commands a recorded
graph applied: what the timed bench (``bench.bench``) and the instruction counts
(``bench.instructions``) both take, so neither imports the other's module for them."""

from __future__ import annotations

import time
from pathlib import Path

from hopper_interfaces_msgs.msg import RotorState
from hopper_sim.body import physics as physics_mod
from hopper_sim.body.native_step import PhysicsStep
from hopper_sim.body.robot_params import load_robot_params
from hopper_sim.body.simulator import HopperSimulator
from hopper_sim.common import contract
from hopper_sim.common.contract import Phase
from hopper_sim.common.lazy_pybullet import pb
from hopper_sim.common.ros_time import NS_PER_S
from hopper_sim.nodes.sim_params import sim_config
from hopper_sim.recording.bag_reader import read_bag
from hopper_sim.wire.cdr import HEADER_FIELDS, reader

READ_HELD = reader(RotorState, [*HEADER_FIELDS[:2], "commanded_omega_rad_s"])


def bench_core(
    duration_s: float,
    physics_step: PhysicsStep,
    omega: float = 42.5,
    floor: bool = False,
    omegas: list[float] | None = None,
) -> tuple[float, float | None]:
    """RTF of the bare core holding ``omega`` (rad/s), or ``omegas[k]`` over period k (a
    graph's commands: the same trial's physics); with ``floor``, also of stepSimulation
    alone inside the same run (timed by a wrapper around each call, which slows the run it
    times: the core's reference runs go without it)."""
    inside = [0.0]
    real_step = pb.stepSimulation

    def timed(physicsClientId):
        t = time.perf_counter()
        real_step(physicsClientId=physicsClientId)
        inside[0] += time.perf_counter() - t

    cfg = sim_config(duration_s=duration_s, physics_step=physics_step.value)
    sim = HopperSimulator(load_robot_params(), cfg)
    if floor:
        physics_mod.pb.stepSimulation = timed
    try:
        inside[0] = 0.0
        held = iter(omegas or ())
        t0 = time.perf_counter()
        while sim.phase is Phase.RUNNING:
            sim.reading()
            sim.advance(next(held, omega))
        wall = time.perf_counter() - t0
    finally:
        physics_mod.pb.stepSimulation = real_step
        sim.close()
    return duration_s / wall, (duration_s / inside[0] if floor else None)


def applied_omegas(run_dir: Path) -> list[float]:
    """The rotor omegas (rad/s) a recorded trial's simulator applied, control period by
    control period (each rotor state carries the omega held over the period before it)."""
    applied = {}
    for m in read_bag(run_dir):
        if m.topic.name == contract.ROTOR_STATE:
            sec, nsec, held = READ_HELD(m.data)
            applied[sec * NS_PER_S + nsec] = held
    return [applied[t] for t in sorted(applied)][1:]  # t_0: none held yet
