"""Trial metrics, one definition for the live recorder and the offline analysis (no rclpy).

- mean and minimum distance: over the trial's GoalDistance readings, one per control
  period (a reading re-sent while the lockstep simulator waits counts once), up to and
  including the reading stamped with the trial's end (whatever order topics arrive in);
- switches: times omega passes from one attractor's basin to another's (boundaries at
  the maxima of U between neighbouring attractors), at the control rate, from AsmState,
  over the steps the simulator acted on (an answer to the final reading, after the trial
  ended, is not counted, whatever order it arrives in);
- unstable: the trial ended with TrialStatus.PHASE_UNSTABLE, and when.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from itertools import pairwise

from hopper_sim.common.contract import TERMINAL_PHASES, Phase


@dataclass
class TrialMetrics:
    readings: int = 0
    distance_m: float = math.nan
    sum_distance_m: float = 0.0
    min_distance_m: float = math.inf
    unstable: bool = False
    unstable_time_s: float = math.nan
    end_time_s: float = math.nan
    end_ns: int | None = None  # stamp of the terminal TrialStatus
    last_reading_ns: int = -1
    _basins: dict[int, int] = field(default_factory=dict)  # reading stamp -> basin

    @property
    def mean_distance_m(self) -> float:
        return self.sum_distance_m / self.readings if self.readings else math.nan

    @property
    def ended(self) -> bool:
        return self.end_ns is not None

    @property
    def switches(self) -> int:
        # the answer to the final reading is never applied
        cutoff = self.end_ns if self.ended else math.inf
        seq = [b for t, b in sorted(self._basins.items()) if t < cutoff]
        return sum(1 for a, b in pairwise(seq) if a != b)

    def on_distance(self, stamp_ns: int, distance_m: float) -> bool:
        """A GoalDistance reading; True if it was new and counted."""
        if stamp_ns <= self.last_reading_ns or (self.ended and stamp_ns > self.end_ns):
            return False
        self.last_reading_ns = stamp_ns
        self.readings += 1
        self.distance_m = distance_m
        self.sum_distance_m += distance_m
        self.min_distance_m = min(self.min_distance_m, distance_m)
        return True

    def on_basin(self, stamp_ns: int, basin: int) -> None:
        """The ASM's basin index after the step answering the reading at ``stamp_ns``."""
        self._basins.setdefault(stamp_ns, basin)

    def on_status(self, phase: int, stamp_ns: int) -> None:
        if self.ended or phase not in TERMINAL_PHASES:
            return
        self.end_ns = stamp_ns
        sim_time_s = stamp_ns * 1e-9
        self.end_time_s = sim_time_s
        if phase == Phase.UNSTABLE:
            self.unstable, self.unstable_time_s = True, sim_time_s
