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
from bisect import bisect_left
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
    # the basins in stamp order: their stamps, and the switches up to each one (a metric
    # is published per reading: counting from the start each time cost O(n) a reading)
    _times: list[int] = field(default_factory=list)
    _prefix: list[int] = field(default_factory=list)

    @property
    def mean_distance_m(self) -> float:
        return self.sum_distance_m / self.readings if self.readings else math.nan

    @property
    def ended(self) -> bool:
        return self.end_ns is not None

    @property
    def switches(self) -> int:
        # the answer to the final reading is never applied
        n = bisect_left(self._times, self.end_ns) if self.ended else len(self._times)
        return self._prefix[n - 1] if n else 0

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
        if stamp_ns in self._basins:
            return
        self._basins[stamp_ns] = basin
        if self._times and stamp_ns < self._times[-1]:  # out of stamp order: count again
            self._times = sorted(self._basins)
            seq = [self._basins[t] for t in self._times]
            self._prefix = [0]
            for a, b in pairwise(seq):
                self._prefix.append(self._prefix[-1] + (a != b))
            return
        last = self._basins[self._times[-1]] if self._times else basin
        self._times.append(stamp_ns)
        self._prefix.append((self._prefix[-1] if self._prefix else 0) + (basin != last))

    def on_status(self, phase: int, stamp_ns: int) -> None:
        if self.ended or phase not in TERMINAL_PHASES:
            return
        self.end_ns = stamp_ns
        sim_time_s = stamp_ns * 1e-9
        self.end_time_s = sim_time_s
        if phase == Phase.UNSTABLE:
            self.unstable, self.unstable_time_s = True, sim_time_s
