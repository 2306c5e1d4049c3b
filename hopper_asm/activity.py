"""Activity (sensory feedback) functions A(t) of the ASM.

- ``k_over_d``: the paper's Eq. 14, A = k / d, with a small floor on d (the paper adds a
  small constant where d = 0).
- ``progress``: one of the paper's future-work directions (Sec. 4.2: A should reflect
  whether the current behaviour brings the robot to the goal): A = k * max(a_min, v / v_ref),
  v the approach speed -dd/dt low-passed over tau. Approaching at v_ref gives A = k;
  standing still or receding gives a_min * k, where the noise dominates and the robot
  explores.
- ``bearing``: the paper's other future-work direction (Sec. 5: a robot with at least two
  sensors, "explicitly aware of its orientation toward the goal"): A is a function of the
  angle beta between the current gait's direction of travel and the direction to the goal,
  A = k * (a_min + (1 - a_min) * (1 + cos beta) / 2): k facing the goal, k * a_min facing
  away (docs/paper.md, "Bearing activity").
- ``constant``: the control of every claim that the feedback guides: A held at one value
  whatever the robot senses, by default the start's k / d (the first reading's), so the
  same ASM and noise run without sensing (docs/guidance.md).
"""

from __future__ import annotations

import enum
import math


class Activity(enum.Enum):
    """Which activity function the ASM uses (asm_node.yaml ``activity``)."""

    K_OVER_D = "k_over_d"
    PROGRESS = "progress"
    BEARING = "bearing"
    CONSTANT = "constant"


class KOverD:
    name = Activity.K_OVER_D.value
    uses_bearing = False

    def __init__(self, k: float, d_floor_m: float):
        self.k, self.d_floor = k, d_floor_m

    def __call__(self, d_m: float, dt_s: float, bearing_rad=None, basin: int = 0) -> float:
        return self.k / max(d_m, self.d_floor)


class Progress:
    name = Activity.PROGRESS.value
    uses_bearing = False

    def __init__(self, k: float, v_ref_m_s: float, tau_s: float, a_min: float):
        self.k, self.v_ref, self.tau, self.a_min = k, v_ref_m_s, tau_s, a_min
        self.prev_d: float | None = None
        self.v = 0.0

    def __call__(self, d_m: float, dt_s: float, bearing_rad=None, basin: int = 0) -> float:
        if self.prev_d is not None and dt_s > 0:
            rate = (self.prev_d - d_m) / dt_s  # approach speed, m/s
            alpha = 1.0 - math.exp(-dt_s / self.tau)
            self.v += alpha * (rate - self.v)
        self.prev_d = d_m
        return self.k * max(self.a_min, self.v / self.v_ref)


class Bearing:
    """A = k * (a_min + (1 - a_min) * (1 + cos beta) / 2), beta = bearing - offset: the
    angle from the current gait's direction of travel (the body's +x turned by that gait's
    offset) to the goal. In [k * a_min, k], largest at beta = 0, falling monotonically
    with |beta|; smooth, so a bearing that wobbles with the hop moves A a little, not by a
    step. The distance does not enter: near the goal a robot facing away still explores.

    ``offsets_rad``: one direction of travel (rad, body frame) per attractor, in the
    attractors' order, or one for all; the gait is the basin omega is in when the reading
    comes (``basin``)."""

    name = Activity.BEARING.value
    uses_bearing = True

    def __init__(self, k: float, a_min: float, offsets_rad, attractors: int = 1):
        if not 0.0 <= a_min <= 1.0:
            raise ValueError(f"bearing_a_min must be in [0, 1], got {a_min}")
        offsets = tuple(float(o) for o in offsets_rad)
        if len(offsets) not in (1, attractors):
            raise ValueError(
                f"bearing_heading_offset_rad needs 1 or {attractors} values (one per "
                f"attractor), got {len(offsets)}"
            )
        self.k, self.a_min = k, a_min
        self.offsets_rad = offsets * attractors if len(offsets) == 1 else offsets

    def __call__(
        self, d_m: float, dt_s: float, bearing_rad: float | None = None, basin: int = 0
    ) -> float:
        if bearing_rad is None:
            raise TypeError("activity 'bearing' needs the bearing reading")
        beta = bearing_rad - self.offsets_rad[basin]
        facing = 0.5 * (1.0 + math.cos(beta))  # 1 facing, 0 away
        return self.k * (self.a_min + (1.0 - self.a_min) * facing)


class Constant:
    """A held at ``a`` whatever is sensed; ``a`` = 0: k / d of the first reading (the
    start's, d floored as ``KOverD``), so the control starts where the feedback does."""

    name = Activity.CONSTANT.value
    uses_bearing = False

    def __init__(self, k: float, d_floor_m: float, a: float):
        if not (math.isfinite(a) and a >= 0.0):
            raise ValueError(f"constant_a must be finite and >= 0, got {a}")
        self.k, self.d_floor = k, d_floor_m
        self.a: float | None = a if a > 0.0 else None

    def __call__(self, d_m: float, dt_s: float, bearing_rad=None, basin: int = 0) -> float:
        if self.a is None:
            self.a = self.k / max(d_m, self.d_floor)
        return self.a
