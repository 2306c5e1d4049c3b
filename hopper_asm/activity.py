"""Activity (sensory feedback) functions A(t) of the ASM.

- ``k_over_d``: the paper's Eq. 14, A = k / d, with a small floor on d (the paper adds a
  small constant where d = 0).
- ``progress``: one of the paper's future-work directions (Sec. 4.2: A should reflect
  whether the current behaviour brings the robot to the goal): A = k * max(a_min, v / v_ref),
  v the approach speed -dd/dt low-passed over tau. Approaching at v_ref gives A = k;
  standing still or receding gives a_min * k, where the noise dominates and the robot
  explores.
"""

from __future__ import annotations

import enum
import math


class Activity(enum.Enum):
    """Which activity function the ASM uses (asm_node.yaml ``activity``)."""

    K_OVER_D = "k_over_d"
    PROGRESS = "progress"


class KOverD:
    name = Activity.K_OVER_D.value

    def __init__(self, k: float, d_floor_m: float):
        self.k, self.d_floor = k, d_floor_m

    def __call__(self, d_m: float, dt_s: float) -> float:
        return self.k / max(d_m, self.d_floor)


class Progress:
    name = Activity.PROGRESS.value

    def __init__(self, k: float, v_ref_m_s: float, tau_s: float, a_min: float):
        self.k, self.v_ref, self.tau, self.a_min = k, v_ref_m_s, tau_s, a_min
        self.prev_d: float | None = None
        self.v = 0.0

    def __call__(self, d_m: float, dt_s: float) -> float:
        if self.prev_d is not None and dt_s > 0:
            rate = (self.prev_d - d_m) / dt_s  # approach speed, m/s
            alpha = 1.0 - math.exp(-dt_s / self.tau)
            self.v += alpha * (rate - self.v)
        self.prev_d = d_m
        return self.k * max(self.a_min, self.v / self.v_ref)
