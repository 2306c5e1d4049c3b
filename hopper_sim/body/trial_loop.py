"""One trial's loop around the stepper (no rclpy): lockstep or real time, the re-send and
the give-up, the hold for a recorder behind the graph, the finish.

The sim node gives it ports (``TrialPorts``): what to publish, how to wait for messages
(one executor round; composed, the delivery inside the process), whether the process is
still running, a wall clock, a logger. The loop holds the rules and the trial's state
(``failure``, the recorder's progress), so they are unit tested with fake ports:

- lockstep: the reading goes out, then the loop waits until the stepper has the command
  stamped with it; while it waits it re-sends the reading once a second (``PHASE_WAITING``
  with it), and gives up (``failure``) after ``REJECTED_RESENDS_LIMIT`` re-sends answered
  only by rejected commands;
- the hold: before each reading, a lockstep trial waits while the recorder's live metrics
  are more than ``recorder_max_lag_s`` behind; a recorder that takes nothing for
  ``RECORDER_STALL_S`` is not waited for again;
- real time: the periods are paced by the wall clock (a lag of more than a period is
  dropped, not caught up, so every period waits for and takes the commands that came);
  the stepper's watchdog stops and resumes the rotor;
- the finish: the final status, the wait for the recorder to take it, the timing report.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from hopper_sim.body.command_rules import Mode, Stepper, Watchdog
from hopper_sim.body.simulator import HopperSimulator, Reading, TipSample
from hopper_sim.common.contract import Phase

# At the end, time for reliable subscribers (the recorder) to take everything sent:
# a writer's unacknowledged samples die with it. 2 s lost the last 0.8 s of the stream
# topics in 1 of 80 campaign trials (two graphs at once: the recorder ~3 s behind); the
# wait ends as soon as all is taken.
ACK_BUDGET_S = 15.0
RECORDER_STALL_S = 30.0  # wall s without the recorder's progress before it is not waited for
RESEND_PERIOD_S = 1.0  # lockstep: the reading is sent again while its answer is missing
# Lockstep: this many re-sent readings answered only by rejected commands end the trial
# (a controller whose range the simulator refuses would otherwise be waited on for ever).
REJECTED_RESENDS_LIMIT = 3


@dataclass
class TrialPorts:
    """What the loop does to the world. ``spin(timeout_s)`` waits up to that long for
    messages and runs their callbacks (the commands reach the stepper, the recorder's
    progress ``TrialLoop.on_recorder``); ``deliver()`` hands over what was published
    (composed; nothing between processes); ``resend_reading()`` publishes the current
    reading's goal distance again; ``log`` has ``info``, ``warning`` and ``error``."""

    publish_reading: Callable[[Reading], None]
    publish_samples: Callable[[list[TipSample]], None]
    publish_status: Callable[[Phase, str], None]
    resend_reading: Callable[[], None]
    spin: Callable[[float], None]
    deliver: Callable[[], None]
    ok: Callable[[], bool]
    log: Any
    now: Callable[[], float] = time.monotonic  # wall s; the stepper's offers use the same


class TrialLoop:
    """The rules of one trial around ``stepper`` (and its ``sim``).

    Args:
        stepper: the command rules (its mode, filter and wall-time accounts).
        ports: see ``TrialPorts``.
        control_dt_s: the control period, s (real time: the pacing).
        real_time_factor: real time: sim s per wall s.
        recorder_max_lag_s: lockstep: how far (sim s) the recorder may be behind.
        serve_period_s: composed: an executor round at least this often (wall s) for the
            other nodes' timers and services; None: never (the waits serve them).
    """

    def __init__(
        self,
        stepper: Stepper,
        ports: TrialPorts,
        *,
        control_dt_s: float,
        real_time_factor: float = 1.0,
        recorder_max_lag_s: float = 0.0,
        serve_period_s: float | None = None,
    ):
        self.stepper, self.ports = stepper, ports
        self.sim: HopperSimulator = stepper.sim
        self.control_dt_s, self.real_time_factor = control_dt_s, real_time_factor
        self.lag_s, self.lag_ns = recorder_max_lag_s, round(recorder_max_lag_s * 1e9)
        self.serve_period_s = serve_period_s
        self.recorder_ns = -1  # the newest stamp the recorder's live metrics carried
        self.hold_for_recorder = False
        self.trial_wall_s = 0.0
        self.started_at: float | None = None  # ports.now() as the loop began
        self.failure = ""  # why the trial could not go on (Phase.FAILED)
        # Composed: why the trial cannot go on because of another node in the process (its
        # recorder cannot write), or "" (checked once per control period).
        self.halt: Callable[[], str] | None = None

    def on_recorder(self, stamp_ns: int) -> None:
        """The recorder's live metrics, stamped ``stamp_ns``: it has taken the trial so far."""
        if stamp_ns > self.recorder_ns:
            self.recorder_ns = stamp_ns

    def halted(self) -> bool:
        if self.halt is not None and not self.failure:
            self.failure = self.halt()
        return bool(self.failure)

    def run(self, hold_for_recorder: bool = False) -> None:
        """The trial until its end, a failure, a halt or the process stopping.
        ``hold_for_recorder``: lockstep, a recorder publishes its live metrics."""
        self.hold_for_recorder = bool(
            hold_for_recorder and self.lag_s and self.stepper.mode is Mode.LOCKSTEP
        )
        t0 = self.started_at = self.ports.now()
        if self.stepper.mode is Mode.LOCKSTEP:
            self._run_lockstep()
        else:
            self._run_realtime()
        self.trial_wall_s = self.ports.now() - t0

    def wait_for_recorder(self, until_ns: int, limit_s: float = RECORDER_STALL_S) -> None:
        """Lockstep: hold the trial until the recorder has taken the reading stamped
        ``until_ns``. Why: a lockstep simulator waits for its controller only; a recorder
        slower than the graph (two graphs on two cores) fell behind by more than the
        middleware keeps (a reader's 5,000 samples, a writer's history) and lost
        messages in 7 of 80 campaign trials. A recorder that makes no progress for
        ``limit_s`` (wall s) is not waited for again."""
        ports = self.ports
        ports.deliver()
        if not self.hold_for_recorder or self.recorder_ns >= until_ns or self.halted():
            return
        t0 = ports.now()
        while self.recorder_ns < until_ns and ports.ok():
            if ports.now() - t0 > limit_s:
                ports.log.warning(
                    f"the recorder took nothing past t = {self.recorder_ns / 1e9:.2f} s for "
                    f"{limit_s:g} s: not holding the trial for it any more"
                )
                self.hold_for_recorder = False
                break
            ports.spin(0.05)
        self.stepper.wall.recorder_wait_s += ports.now() - t0

    def _run_lockstep(self) -> None:
        sim, stepper, ports = self.sim, self.stepper, self.ports
        clock, wall, serve = ports.now, stepper.wall, self.serve_period_s
        publish_reading, publish_samples = ports.publish_reading, ports.publish_samples
        ok = ports.ok
        samples: list[TipSample] = []
        served = clock()
        while ok() and not self.halted():
            self.wait_for_recorder(sim.stamp_ns() - self.lag_ns)
            t0 = clock()
            r = sim.reading()
            publish_reading(r)
            sent = clock()
            # The last period's tip states and markers go out while the controller works
            # on the reading (it runs in another process): this overlaps ~1 ms a period.
            publish_samples(samples)
            t1 = clock()
            wall.publish_s += t1 - t0
            if sim.phase is not Phase.RUNNING:
                return
            if not self.wait_for_command(r):
                return
            t2 = clock()
            samples = stepper.advance_lockstep()
            wall.wait_s += t2 - t1
            wall.round_trips_s.append(t2 - sent)
            wall.physics_s += clock() - t2
            if serve is not None and clock() - served > serve:
                ports.spin(0.0)
                served = clock()

    def wait_for_command(self, r: Reading) -> bool:
        """Wait until the command answering reading ``r`` came (False: the process is
        stopping, or every re-send was answered by rejected commands: ``failure``)."""
        ports, stepper, rejected_by_kind = self.ports, self.stepper, self.stepper.filter.rejected
        ports.deliver()
        waited_since = last_note = ports.now()
        rejected, rejected_resends = sum(rejected_by_kind.values()), 0
        while not stepper.ready:
            ports.spin(0.5)
            now = ports.now()
            if not stepper.ready and now - last_note >= RESEND_PERIOD_S:
                last_note = now
                if sum(rejected_by_kind.values()) > rejected:
                    rejected_resends += 1
                    rejected = sum(rejected_by_kind.values())
                if rejected_resends >= REJECTED_RESENDS_LIMIT:
                    self.failure = self._rejected_failure(r)
                    return False
                ports.log.warning(
                    f"lockstep: waiting {now - waited_since:.0f} s for the command of step "
                    f"{r.step} (t = {r.time_s:.2f} s); re-sending the reading"
                )
                ports.resend_reading()
                ports.publish_status(Phase.WAITING, "waiting for command")
            if not ports.ok():
                return False
        return True

    def _rejected_failure(self, r: Reading) -> str:
        f = self.stepper.filter
        kinds = ", ".join(f"{k} {n}" for k, n in f.rejected.items() if n)
        return (
            f"every command for step {r.step} (t = {r.time_s:.2f} s) was rejected "
            f"({kinds}; accepted range [{f.lo:g}, {f.hi:g}] rad/s)"
        )

    def _run_realtime(self) -> None:
        sim, stepper, ports = self.sim, self.stepper, self.ports
        rtf, now = self.real_time_factor, ports.now
        wall0 = now()
        stepper.start_realtime(wall0)
        while ports.ok() and not self.halted():
            r = sim.reading()
            ports.publish_reading(r)
            if sim.phase is not Phase.RUNNING:
                return
            ports.deliver()  # composed: now, even in a period that runs late
            if (lag := now() - wall0 - r.time_s / rtf) > self.control_dt_s / rtf:
                # more than a period behind: the lag is dropped, not caught up, so sim time
                # never runs ahead of the wall clock (a burst would age the controller's
                # commands in sim time faster than the watchdog's wall clock does)
                wall0 += lag
                stepper.wall.behind_s += lag
            target = wall0 + (r.time_s + self.control_dt_s) / rtf
            while (remaining := target - now()) > 0:
                ports.spin(min(remaining, 0.01))
            omega, event = stepper.realtime_command(t := now())
            if event is Watchdog.TIMED_OUT:
                age_s = t - stepper.last_command_s
                ports.log.warning(
                    f"no rotor command for {age_s:.3f} s (limit {stepper.timeout_s:g} s): "
                    "rotor stopped"
                )
                ports.publish_status(Phase.COMMAND_TIMEOUT, "command_timeout")
            elif event is Watchdog.RESUMED:
                ports.log.info("fresh rotor commands: resuming")
            ports.publish_samples(sim.advance(omega))
            ports.deliver()

    def final_status(self) -> tuple[Phase, str]:
        """The trial's last phase and reason: FAILED with ``failure``, else the sim's."""
        if self.failure:
            return Phase.FAILED, self.failure
        return self.sim.phase, self.sim.reason

    def finish(self) -> dict | None:
        """The final status out, the recorder given the time to take it; the timing report
        (None: the process is stopping, nothing can be sent)."""
        ports = self.ports
        if not ports.ok():
            return None
        phase, reason = self.final_status()
        ports.publish_status(phase, reason)
        # the recorder takes the trial's end before the simulator's writers go away
        self.wait_for_recorder(self.sim.stamp_ns(), limit_s=ACK_BUDGET_S)
        log = ports.log.error if self.failure else ports.log.info
        log(f"trial over: {phase.name.lower()}: {reason}")
        report = self.stepper.wall.report(self.sim.time_s(), self.trial_wall_s)
        ports.log.info("wall time: " + ", ".join(f"{k} {v:.3f}" for k, v in report.items()))
        return report
