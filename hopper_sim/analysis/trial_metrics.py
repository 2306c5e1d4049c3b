"""Trial metrics, one definition for the live recorder and the offline analysis (no rclpy).

- mean and minimum distance: over the trial's GoalDistance readings, one per control
  period (a reading re-sent while the lockstep simulator waits counts once), up to and
  including the reading stamped with the trial's end (whatever order topics arrive in);
  the time of the closest approach: the sim time of the first reading at the minimum;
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

from hopper_sim.common.contract import TERMINAL_PHASES, Phase

# Basins kept in stamp order for out-of-order arrivals (50 s of readings at 20 Hz; between
# one and two windows are kept, ~100 B each)
BASIN_WINDOW = 1000


@dataclass
class TrialMetrics:
    readings: int = 0
    distance_m: float = math.nan
    sum_distance_m: float = 0.0
    min_distance_m: float = math.inf
    min_distance_time_s: float = math.nan  # sim s of the first reading at the minimum
    unstable: bool = False
    unstable_time_s: float = math.nan
    end_time_s: float = math.nan
    end_ns: int | None = None  # stamp of the terminal TrialStatus
    last_reading_ns: int = -1
    # The basins of the newest readings in stamp order: their stamps, basins and the
    # switches up to each one (a metric is published per reading: counting from the start
    # each time cost O(n) a reading). Older ones are folded into ``_folded_*``: kept all,
    # they grew ~2 kB per sim second (a 1e6 s trial: 2 GB).
    _times: list[int] = field(default_factory=list)
    _seq: list[int] = field(default_factory=list)
    _prefix: list[int] = field(default_factory=list)
    _folded_ns: int = -1  # the newest stamp folded; a basin at or before it is dropped
    _folded_basin: int | None = None
    _folded_switches: int = 0  # switches up to and including that basin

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
        return self._prefix[n - 1] if n else self._folded_switches

    def on_distance(self, stamp_ns: int, distance_m: float) -> bool:
        """A GoalDistance reading; True if it was new and counted."""
        if stamp_ns <= self.last_reading_ns or (self.ended and stamp_ns > self.end_ns):
            return False
        self.last_reading_ns = stamp_ns
        self.readings += 1
        self.distance_m = distance_m
        self.sum_distance_m += distance_m
        if distance_m < self.min_distance_m:
            self.min_distance_m, self.min_distance_time_s = distance_m, stamp_ns * 1e-9
        return True

    def on_basin(self, stamp_ns: int, basin: int) -> None:
        """The ASM's basin index after the step answering the reading at ``stamp_ns`` (the
        first one for a stamp stands). Any order within the newest ``BASIN_WINDOW``
        readings; one older than that is dropped (AsmState comes from one publisher, in
        order; a recorder is never more than ``recorder_max_lag_s``, 40 readings, behind)."""
        times = self._times
        if stamp_ns <= self._folded_ns:
            return
        if not times or stamp_ns > times[-1]:
            last = self._seq[-1] if times else self._folded_basin
            before = self._prefix[-1] if times else self._folded_switches
            times.append(stamp_ns)
            self._seq.append(basin)
            self._prefix.append(before + (last is not None and basin != last))
        else:
            i = bisect_left(times, stamp_ns)
            if times[i] == stamp_ns:
                return
            times.insert(i, stamp_ns)
            self._seq.insert(i, basin)
            self._prefix.insert(i, 0)
            self._recount(i)
        if len(times) > 2 * BASIN_WINDOW:
            self._fold(len(times) - BASIN_WINDOW)

    def _recount(self, i: int) -> None:
        """The switch counts from index ``i`` on (after a basin came out of order)."""
        seq, prefix = self._seq, self._prefix
        last = seq[i - 1] if i else self._folded_basin
        count = prefix[i - 1] if i else self._folded_switches
        for k in range(i, len(seq)):
            count += last is not None and seq[k] != last
            prefix[k], last = count, seq[k]

    def _fold(self, n: int) -> None:
        """Fold the oldest ``n`` basins into the counts (amortised O(1) a basin)."""
        self._folded_ns = self._times[n - 1]
        self._folded_basin = self._seq[n - 1]
        self._folded_switches = self._prefix[n - 1]
        del self._times[:n], self._seq[:n], self._prefix[:n]

    def on_status(self, phase: int, stamp_ns: int) -> None:
        if self.ended or phase not in TERMINAL_PHASES:
            return
        self.end_ns = stamp_ns
        sim_time_s = stamp_ns * 1e-9
        self.end_time_s = sim_time_s
        if phase == Phase.UNSTABLE:
            self.unstable, self.unstable_time_s = True, sim_time_s
