"""Validation of rotor commands before they reach the motor (no rclpy).

A command is applied only if omega is finite, within [omega_min, omega_max] and its stamp
lies in the window the caller allows (lockstep: exactly the current step; real time: not
older than the newest command applied). Each rejection is counted by kind (published
in TrialStatus) and reported through ``log`` at most once per ``log_period_s`` per kind.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable


class CommandFilter:
    def __init__(
        self,
        omega_min_rad_s: float,
        omega_max_rad_s: float,
        log: Callable[[str], None] = print,
        log_period_s: float = 1.0,
    ):
        self.lo, self.hi = float(omega_min_rad_s), float(omega_max_rad_s)
        self.log, self.log_period_s = log, log_period_s
        self.applied = 0
        self.rejected = {"non_finite": 0, "out_of_range": 0, "stale": 0, "foreign": 0}
        self._last_log = {k: -math.inf for k in self.rejected}

    def accept(self, omega: float, stamp_ns: int, min_ns: int, max_ns: int | None = None) -> bool:
        """True if the command may be applied; counts and logs it otherwise."""
        if not isinstance(omega, (int, float)) or not math.isfinite(omega):
            return self._reject("non_finite", f"omega={omega!r} is not finite")
        if not self.lo <= omega <= self.hi:
            return self._reject(
                "out_of_range", f"omega={omega:g} rad/s outside [{self.lo:g}, {self.hi:g}]"
            )
        if stamp_ns < min_ns or (max_ns is not None and stamp_ns > max_ns):
            window = f"[{min_ns}, {max_ns if max_ns is not None else 'inf'}]"
            return self._reject("stale", f"stamp {stamp_ns} ns outside {window} ns")
        self.applied += 1
        return True

    def reject_foreign(self, controller: str, ours: str) -> bool:
        """A command from another controller than the graph's: counted, never applied."""
        return self._reject("foreign", f"from '{controller}', not this graph's '{ours}'")

    def _reject(self, kind: str, why: str) -> bool:
        self.rejected[kind] += 1
        now = time.monotonic()
        if now - self._last_log[kind] >= self.log_period_s:
            self._last_log[kind] = now
            self.log(f"rejected rotor command ({kind}, {self.rejected[kind]} so far): {why}")
        return False
