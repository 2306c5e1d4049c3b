"""Where each gait of a body travels in its own frame: the offsets of the bearing
activity (``asm_node.yaml`` ``bearing_heading_offset_rad``, docs/paper.md "Bearing
activity").

A robot aware of its orientation towards the goal (Sec. 5) needs to know which way its
current gait carries it; a body's gaits need not go along its +x. Each attractor's omega
is held constant (no controller, Sec. 3.2's runs) and J's displacement over each second
is read in the body's frame at that second (its heading half-way through). The direction
is their circular mean, each second weighted by its length: a hop's wobble and a turn
average out, what the gait does persistently remains. ``resultant`` (0-1) says how
persistent that direction is.

The offsets come from the body alone, before any goal-approach run with the bearing
activity: nothing of Fig. 9 steers them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from hopper_sim.body.robot_params import RobotParams
from hopper_sim.science.goal.trial import constant_run


@dataclass(frozen=True)
class GaitDirection:
    omega_rad_s: float
    direction_rad: float  # J's mean direction of travel, body frame, from +x counter-clockwise
    resultant: float  # 0-1: the weighted mean's length (1: always the same direction)
    speed_mm_s: float  # J's path over the seconds, per second


def body_frame_travel(t_s, xy_m, heading_rad, from_s: float, every_s: float = 1.0):
    """J's displacements (m, per ``every_s`` s from ``from_s`` s on), each turned into
    the body frame by the heading (rad, unwrapped) half-way through it: ``(angles (rad),
    lengths (m), seconds)``."""
    t, xy, h = (np.asarray(a, float) for a in (t_s, xy_m, heading_rad))
    keep = t >= from_s
    t, xy, h = t[keep], xy[keep], h[keep]
    n = max(1, round(every_s / float(np.median(np.diff(t)))))
    t, xy, h = t[::n], xy[::n], h[::n]
    step = np.diff(xy, axis=0)
    mid = h[:-1] + 0.5 * np.diff(h)
    return np.arctan2(step[:, 1], step[:, 0]) - mid, np.hypot(*step.T), float(t[-1] - t[0])


def gait_direction(params: RobotParams, omega_rad_s: float, duration_s: float = 60.0,
                   from_s: float = 10.0) -> GaitDirection:  # fmt: skip
    """``omega_rad_s`` held for ``duration_s`` s of sim time; the direction of travel
    from ``from_s`` s on (the first seconds: the spin-up)."""
    run = constant_run(params, float(omega_rad_s), float(duration_s))
    if run["unstable"]:
        return GaitDirection(float(omega_rad_s), math.nan, math.nan, math.nan)
    ang, w, span_s = body_frame_travel(run["t"], run["xy"], run["heading"], from_s)
    c, s = float(np.sum(w * np.cos(ang))), float(np.sum(w * np.sin(ang)))
    total = float(np.sum(w))
    return GaitDirection(
        float(omega_rad_s), math.atan2(s, c), math.hypot(c, s) / total if total else 0.0,
        1e3 * total / span_s,
    )  # fmt: skip
