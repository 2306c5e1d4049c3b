"""Which rotor command the simulator applies, and when (no rclpy).

The sim node feeds arriving commands in (``offer``) and asks what to do next; this class
holds the rules and the accounts, so they are unit tested without ROS:

- lockstep: only a command stamped exactly with the current reading's stamp is applied,
  once, over the next control period; the simulator waits for it;
- real time: the latest valid command (never older than the newest one applied) is held;
  with none for ``command_timeout_s`` the rotor stops (the watchdog) until one comes;
- where the wall time goes (physics, publishing, waiting) and the reading -> command round
  trip per step, for the timing report the benchmark reads.
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass, field

import numpy as np

from hopper_sim.body.command_filter import CommandFilter
from hopper_sim.body.simulator import HopperSimulator, TipSample
from hopper_sim.common.contract import Mode  # the contract's: the recording reads it too


class Watchdog(enum.Enum):
    """What the real-time watchdog did on this period."""

    QUIET = "quiet"
    TIMED_OUT = "timed_out"  # no fresh command for command_timeout_s: rotor stopped
    RESUMED = "resumed"  # fresh commands again after a time-out


class RoundTrips:
    """The lockstep round trips (s) as a histogram of fixed size: a list of every one grew
    ~0.65 kB per sim second (32 B a step). Log-spaced bins, ``BINS_PER_DECADE`` a decade
    from ``LOW_S`` to ``HIGH_S`` (values outside go to the end bins): a percentile is
    within 0.25 % of the exact one."""

    LOW_S, HIGH_S, BINS_PER_DECADE = 1e-7, 1e3, 500

    def __init__(self, values_s=()):
        self._decades = math.log10(self.HIGH_S / self.LOW_S)
        self.counts = [0] * (round(self._decades * self.BINS_PER_DECADE) + 1)
        self.n = 0
        for v in values_s:
            self.append(v)

    def append(self, value_s: float) -> None:
        k = math.log10(value_s / self.LOW_S) * self.BINS_PER_DECADE if value_s > 0 else 0
        self.counts[min(max(round(k), 0), len(self.counts) - 1)] += 1
        self.n += 1

    def __len__(self) -> int:
        return self.n

    def percentiles(self, qs: list[float]) -> list[float]:
        """As ``np.percentile`` (linear between ranks), each value its bin's centre."""
        cum = np.cumsum(self.counts)
        centres = self.LOW_S * 10.0 ** (np.arange(len(self.counts)) / self.BINS_PER_DECADE)

        def at(rank: int) -> float:  # the value of the rank-th smallest (from 0)
            return float(centres[np.searchsorted(cum, rank, side="right")])

        out = []
        for q in qs:
            rank = q / 100 * (self.n - 1)
            lo, hi = at(math.floor(rank)), at(math.ceil(rank))
            out.append(lo + (hi - lo) * (rank - math.floor(rank)))
        return out


@dataclass
class WallTime:
    """Wall seconds spent per activity over a trial, and the lockstep round trips (s)."""

    physics_s: float = 0.0
    publish_s: float = 0.0
    wait_s: float = 0.0
    recorder_wait_s: float = 0.0  # lockstep: held for a recorder behind its publishers
    behind_s: float = 0.0  # real time: lag dropped in periods that ran late
    round_trips_s: RoundTrips = field(default_factory=RoundTrips)

    def __post_init__(self):
        if not isinstance(self.round_trips_s, RoundTrips):  # a list of values (s)
            self.round_trips_s = RoundTrips(self.round_trips_s)

    def report(self, sim_time_s: float, trial_wall_s: float) -> dict:
        """The timing report (YAML-ready): seconds, and round-trip percentiles in ms."""
        out = {
            "sim_time_s": sim_time_s,
            "trial_wall_s": trial_wall_s,
            "physics_s": self.physics_s,
            "publish_s": self.publish_s,
            "wait_s": self.wait_s,
            "recorder_wait_s": self.recorder_wait_s,
            "behind_s": self.behind_s,
        }
        if self.round_trips_s:
            p50, p99 = self.round_trips_s.percentiles([50, 99])
            out.update(round_trip_median_ms=p50 * 1e3, round_trip_p99_ms=p99 * 1e3)
        return out


class Stepper:
    """The command rules of one trial around a ``HopperSimulator``.

    Args:
        sim: the trial's simulator (its stamp defines the current step).
        command_filter: validates commands (range, finiteness, stamp window) and counts.
        mode: lockstep or real time.
        command_timeout_s: real time: the watchdog's limit, s.
    """

    def __init__(
        self,
        sim: HopperSimulator,
        command_filter: CommandFilter,
        mode: Mode,
        command_timeout_s: float,
        controller: str = "",
    ):
        """``controller``: the node name whose commands apply ("": the first controller
        whose command is accepted, pinned from then on)."""
        self.sim, self.filter, self.mode = sim, command_filter, mode
        self.controller = controller
        self.timeout_s = command_timeout_s
        self.pending: float | None = None  # lockstep: the command of the current step
        self.latest_omega = 0.0  # real time: last valid command
        self.newest_ns = 0
        self.last_command_s: float | None = None
        self.timed_out = False
        self.pinned = False  # the controller was chosen by its first accepted command
        self.wall = WallTime()

    def offer(self, omega_rad_s: float, stamp_ns: int, now_s: float, controller: str = "") -> bool:
        """A command from ``controller`` arrived at wall time ``now_s`` (s); True if it
        will be applied."""
        if self.controller and controller != self.controller:
            return self.filter.reject_foreign(controller, self.controller)
        accepted = self._offer(omega_rad_s, stamp_ns, now_s)
        if accepted and not self.controller:
            self.controller = controller  # pinned: the first controller that answers
            self.pinned = True
        return accepted

    def _offer(self, omega_rad_s: float, stamp_ns: int, now_s: float) -> bool:
        if self.mode is Mode.LOCKSTEP:
            current = self.sim.stamp_ns()
            if self.filter.accept(omega_rad_s, stamp_ns, current, current):
                self.pending = float(omega_rad_s)
                return True
            return False
        if self.filter.accept(omega_rad_s, stamp_ns, self.newest_ns):
            self.newest_ns, self.latest_omega = stamp_ns, float(omega_rad_s)
            self.last_command_s = now_s
            return True
        return False

    @property
    def ready(self) -> bool:
        """Lockstep: the current step's command has come."""
        return self.pending is not None

    def advance_lockstep(self) -> list[TipSample]:
        """Apply the current step's command over one control period."""
        omega, self.pending = self.pending, None
        if omega is None:
            raise RuntimeError("no command for the current step")
        return self.sim.advance(omega)

    def start_realtime(self, now_s: float) -> None:
        """Real time: the watchdog counts from ``now_s`` (s)."""
        self.last_command_s = now_s

    def realtime_command(self, now_s: float) -> tuple[float, Watchdog]:
        """Real time: the omega (rad/s) to hold over the next period and the watchdog's
        event at wall time ``now_s`` (s)."""
        stale = self.last_command_s is None or now_s - self.last_command_s > self.timeout_s
        event = Watchdog.QUIET
        if stale and not self.timed_out:
            event = Watchdog.TIMED_OUT
        elif self.timed_out and not stale:
            event = Watchdog.RESUMED
        self.timed_out = stale
        return (0.0 if stale else self.latest_omega), event
