"""The sim node's trial loop without ROS: lockstep waits for the command stamped with its
reading, re-sends it once a second of wall time and gives up on a controller whose every
answer is rejected; a lockstep trial is held while the recorder lags and released when it
catches up; real time is paced by the wall clock; the finish sends the right status.

The ports are fakes: a wall clock that moves only when the loop waits (by the time it
asks to wait), a controller and a recorder that act when the loop spins or delivers."""

from __future__ import annotations

import numpy as np
import pytest

from hopper_sim.body.command_filter import CommandFilter
from hopper_sim.body.command_rules import Mode, Stepper
from hopper_sim.body.simulator import Reading
from hopper_sim.body.trial_loop import (
    ACK_BUDGET_S,
    RECORDER_STALL_S,
    REJECTED_RESENDS_LIMIT,
    TrialLoop,
    TrialPorts,
)
from hopper_sim.common.contract import Phase

DT_S = 0.05
DT_NS = 50_000_000


class FakeSim:
    """What the loop and the stepper use of a simulator: a step counter, no physics."""

    def __init__(self, steps: int):
        self.step, self.steps = 0, steps
        self.phase, self.reason = Phase.RUNNING, ""
        self.applied: list[float] = []

    def stamp_ns(self) -> int:
        return self.step * DT_NS

    def time_s(self) -> float:
        return self.step * DT_S

    def reading(self) -> Reading:
        return Reading(self.step, self.time_s(), self.stamp_ns(), 1.0, np.zeros(3), 0.0, 0.0)

    def advance(self, omega: float) -> list:
        self.applied.append(omega)
        self.step += 1
        if self.step >= self.steps:
            self.phase, self.reason = Phase.FINISHED, "duration reached"
        return [f"samples of step {self.step - 1}"]


class World:
    """The fake ports. ``controller(world, reading)`` and ``recorder(world)`` run at each
    spin (and, with ``composed``, at each delivery); ``events`` is what went out."""

    def __init__(self, controller=None, recorder=None, composed: bool = False):
        self.t = 100.0
        self.running = True
        self.controller, self.recorder, self.composed = controller, recorder, composed
        self.events: list[tuple] = []
        self.logs: list[tuple[str, str]] = []
        self.last: Reading | None = None
        self.loop: TrialLoop | None = None

    def ports(self) -> TrialPorts:
        return TrialPorts(
            self.reading, self.samples, self.status, self.resend, self.spin, self.deliver,
            lambda: self.running, self, now=lambda: self.t,
        )  # fmt: skip

    # the logger port
    def info(self, text: str) -> None:
        self.logs.append(("info", text))

    def warning(self, text: str) -> None:
        self.logs.append(("warning", text))

    def error(self, text: str) -> None:
        self.logs.append(("error", text))

    # the publishing ports
    def reading(self, r: Reading) -> None:
        self.last = r
        self.events.append(("reading", r.step, self.t))

    def samples(self, samples: list) -> None:
        self.events.append(("samples", tuple(samples)))

    def status(self, phase: Phase, reason: str) -> None:
        self.events.append(("status", phase, reason))

    def resend(self) -> None:
        self.events.append(("resend", self.last.step))

    # waiting
    def spin(self, timeout_s: float) -> None:
        self.events.append(("spin", timeout_s))
        self.t += timeout_s
        self._others()

    def deliver(self) -> None:
        if self.composed:
            self._others()

    def _others(self) -> None:
        if self.controller is not None and self.last is not None:
            self.controller(self, self.last)
        if self.recorder is not None:
            self.recorder(self)

    def offer(self, omega: float, stamp_ns: int) -> bool:
        return self.loop.stepper.offer(omega, stamp_ns, self.t, "ctl")

    def of(self, kind: str) -> list[tuple]:
        return [e for e in self.events if e[0] == kind]

    def warnings(self) -> list[str]:
        return [text for level, text in self.logs if level == "warning"]


def make(world: World, steps=4, mode=Mode.LOCKSTEP, timeout_s=0.5, **kw) -> TrialLoop:
    sim = FakeSim(steps)
    stepper = Stepper(sim, CommandFilter(0.0, 100.0, log=lambda _m: None), mode, timeout_s)
    world.loop = TrialLoop(stepper, world.ports(), control_dt_s=DT_S, **kw)
    return world.loop


def answer(omega: float = 30.0):
    """A controller answering every reading at once with ``omega``."""

    def controller(world: World, r: Reading) -> None:
        if not world.loop.stepper.ready and world.loop.sim.step == r.step:
            world.offer(omega, r.stamp_ns)

    return controller


def test_lockstep_applies_only_the_command_stamped_with_its_reading():
    spins: dict[int, int] = {}

    def controller(world: World, r: Reading) -> None:
        spins[r.step] = spins.get(r.step, 0) + 1
        if spins[r.step] == 1:  # first the previous and the next step's answers: stale
            world.offer(99.0, r.stamp_ns - DT_NS)
            world.offer(99.0, r.stamp_ns + DT_NS)
        else:
            world.offer(10.0 + r.step, r.stamp_ns)

    world = World(controller)
    loop = make(world, steps=4)
    loop.run()
    assert loop.sim.applied == [10.0, 11.0, 12.0, 13.0]  # no 99 ever applied
    assert spins == {0: 2, 1: 2, 2: 2, 3: 2}  # it waited through the stale answers
    assert loop.stepper.filter.rejected["stale"] == 8 and loop.stepper.filter.applied == 4
    assert [e[1] for e in world.of("reading")] == [0, 1, 2, 3, 4]  # 4: the end's reading
    # each period's samples go out after the next reading
    assert world.of("samples")[1] == ("samples", ("samples of step 0",))
    assert world.of("resend") == [] and not loop.failure and loop.trial_wall_s == 4.0


def test_lockstep_resends_the_reading_once_a_second_of_wall_time_while_waiting():
    world = World()
    loop = make(world, steps=2)

    def late_controller(w: World, r: Reading) -> None:
        if w.t >= 103.2 and not loop.stepper.ready:  # silent for 3.2 s, then answers
            w.offer(30.0, r.stamp_ns)

    world.controller = late_controller
    loop.run()
    assert world.of("resend") == [("resend", 0)] * 3  # at 1, 2 and 3 s of waiting
    assert world.of("status").count(("status", Phase.WAITING, "waiting for command")) == 3
    waits = [w for w in world.warnings() if w.startswith("lockstep: waiting")]
    assert [w.split()[2] for w in waits] == ["1", "2", "3"]  # "waiting N s"
    assert loop.sim.applied == [30.0, 30.0] and not loop.failure  # a late answer: goes on


def test_lockstep_gives_up_when_every_resent_reading_is_answered_by_rejected_commands():
    world = World(lambda w, r: w.offer(150.0, r.stamp_ns))  # out of range, every time
    loop = make(world, steps=10)
    loop.run()
    assert loop.sim.applied == [] and loop.failure.startswith("every command for step 0")
    assert "out_of_range" in loop.failure and "accepted range [0, 100] rad/s" in loop.failure
    # the limit's re-send ends the trial instead of going out
    assert len(world.of("resend")) == REJECTED_RESENDS_LIMIT - 1
    report = loop.finish()
    assert world.events[-1] == ("status", Phase.FAILED, loop.failure)
    assert ("error", f"trial over: failed: {loop.failure}") in world.logs
    assert report["sim_time_s"] == 0.0


def test_a_silent_controller_is_waited_for_not_given_up():
    world = World()  # no controller at all
    loop = make(world, steps=2)

    def stop_after_a_while(w: World, r: Reading) -> None:
        w.running = w.t < 109.5  # the process is stopped after 9.5 s

    world.controller = stop_after_a_while
    loop.run()
    assert not loop.failure and loop.sim.applied == []
    assert len(world.of("resend")) == 9  # one a second, never a failure for silence
    assert loop.finish() is None and world.events[-1][0] != "status"  # nothing sent


def test_lockstep_holds_while_the_recorder_lags_and_goes_on_when_it_catches_up():
    def recorder(w: World) -> None:
        if w.t >= 100.28:  # stalled for 0.3 s of wall time, then takes everything sent
            w.loop.on_recorder(w.last.stamp_ns)

    world = World(answer(), recorder, composed=True)
    loop = make(world, steps=5, recorder_max_lag_s=0.1)  # two periods
    loop.run(hold_for_recorder=True)
    # held before reading 2 (stamp 0.1 s; the recorder at nothing), for 6 waits of 0.05 s
    order = [e[:2] for e in world.events if e[0] in ("reading", "spin")]
    assert order[:9] == [("reading", 0), ("reading", 1), *[("spin", 0.05)] * 6, ("reading", 2)]
    assert loop.stepper.wall.recorder_wait_s == pytest.approx(0.3)
    assert loop.sim.applied == [30.0] * 5 and not world.warnings()
    assert len(world.of("spin")) == 6  # once caught up, never held again
    report = loop.finish()
    assert report["recorder_wait_s"] == pytest.approx(0.3)
    assert world.of("status")[-1] == ("status", Phase.FINISHED, "duration reached")


def test_a_recorder_that_takes_nothing_is_let_go_after_the_stall_limit():
    world = World(answer(), composed=True)
    loop = make(world, steps=4, recorder_max_lag_s=0.05)
    loop.run(hold_for_recorder=True)
    assert loop.sim.applied == [30.0] * 4  # the trial went on without it
    assert len(world.warnings()) == 1 and "not holding the trial" in world.warnings()[0]
    assert RECORDER_STALL_S < loop.stepper.wall.recorder_wait_s <= RECORDER_STALL_S + 0.05 + 1e-6
    assert not loop.hold_for_recorder
    t = world.t
    loop.finish()
    assert world.t == t  # the finish does not wait for it either


def test_no_hold_without_a_recorder_or_a_lag():
    for hold, lag in ((False, 2.0), (True, 0.0)):
        world = World(answer(), composed=True)
        loop = make(world, steps=3, recorder_max_lag_s=lag)
        loop.run(hold_for_recorder=hold)
        assert loop.sim.applied == [30.0] * 3 and world.of("spin") == []


def test_the_finish_waits_until_the_recorder_took_the_final_status():
    def recorder(w: World) -> None:
        if w.last is None:
            return
        if ("status", Phase.FINISHED, "duration reached") not in w.events:
            w.loop.on_recorder(w.last.stamp_ns)  # keeps up with the trial ...
        elif w.t >= 100.48:  # ... and takes its end 0.5 s after it was sent
            w.loop.on_recorder(w.loop.sim.stamp_ns())

    world = World(answer(), recorder, composed=True)
    loop = make(world, steps=3, recorder_max_lag_s=1.0)
    loop.run(hold_for_recorder=True)
    before = world.t
    report = loop.finish()
    assert world.t - before == pytest.approx(0.5)  # until the recorder had it, < the budget
    assert world.t - before < ACK_BUDGET_S
    assert ("info", "trial over: finished: duration reached") in world.logs
    assert report["sim_time_s"] == 3 * DT_S and report["trial_wall_s"] == loop.trial_wall_s
    assert any(text.startswith("wall time: sim_time_s 0.150") for _lvl, text in world.logs)


def test_a_halt_from_another_node_ends_the_trial_failed():
    world = World(answer(), composed=True)
    loop = make(world, steps=10)
    loop.halt = lambda: "the recorder could not write the bag" if loop.sim.step >= 2 else ""
    loop.run()
    assert loop.sim.applied == [30.0, 30.0]
    loop.finish()
    assert world.events[-1] == ("status", Phase.FAILED, "the recorder could not write the bag")


def test_composed_serves_the_executor_at_most_once_a_serve_period():
    world = World(answer(), composed=True)
    loop = make(world, steps=9, serve_period_s=0.25)

    def slow_sim(omega: float, advance=loop.sim.advance) -> list:
        world.t += 0.1  # each period takes 0.1 s of wall time
        return advance(omega)

    loop.sim.advance = slow_sim  # the stepper calls the sim's advance
    loop.run()
    # served after the periods that end at 0.3, 0.6 and 0.9 s of wall time
    assert world.of("spin") == [("spin", 0.0)] * 3


def test_realtime_is_paced_by_the_wall_clock_and_the_watchdog_stops_and_resumes():
    def controller(w: World, r: Reading) -> None:
        if r.step < 4 or r.step >= 10:  # silent over steps 4-9
            w.offer(30.0, r.stamp_ns)

    world = World(controller, composed=True)
    loop = make(world, steps=12, mode=Mode.REALTIME, timeout_s=0.06, real_time_factor=2.0)
    loop.run()
    starts = [t - 100.0 for _k, _step, t in world.of("reading")]
    assert starts == pytest.approx([k * DT_S / 2.0 for k in range(13)])  # 2x real time
    # the last command at 0.1 s (period 3's end): 0.05 s old at period 5's end, held;
    # 0.075 s old at period 6's, stopped; fresh again with reading 10
    assert loop.sim.applied == [30.0] * 6 + [0.0] * 4 + [30.0] * 2
    assert world.of("status") == [("status", Phase.COMMAND_TIMEOUT, "command_timeout")]
    assert world.warnings() == ["no rotor command for 0.075 s (limit 0.06 s): rotor stopped"]
    assert ("info", "fresh rotor commands: resuming") in world.logs


def test_realtime_drops_a_lag_instead_of_catching_up_and_still_takes_commands():
    """A period that takes 0.2 s of wall time (four periods at real time): the periods after
    it are paced from where it ended, not run back to back, and the commands that came
    during it are taken in the late period (no false watchdog stop)."""
    world = World(answer(), composed=False)
    loop = make(world, steps=8, mode=Mode.REALTIME, timeout_s=0.5)

    def slow_once(omega: float, advance=loop.sim.advance) -> list:
        if loop.sim.step == 2:
            world.t += 0.2
        return advance(omega)

    loop.sim.advance = slow_once
    loop.run()
    starts = [t - 100.0 for _k, _step, t in world.of("reading")]
    # periods 0-2 on time; period 2 ends 0.2 s late; from there every 0.05 s again
    assert starts[:3] == pytest.approx([0.0, 0.05, 0.10])
    assert list(np.diff(starts[3:])) == pytest.approx([DT_S] * 5)
    assert loop.stepper.wall.behind_s == pytest.approx(0.2)
    assert loop.sim.applied == [30.0] * 8 and not world.warnings()
