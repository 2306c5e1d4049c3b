"""Steering of the two gaits over long runs, on the physics core alone.

The characterization's statistics span t = 5..10 s (Sec. 3.2); a heading that turns by a
degree a second hides in 5 s of a slow gait. The goal approach of Sec. 4 needs the slow
gait to turn the heading (so fast runs start in new directions) and the fast gait to hold
it (docs/calibration.md). This probe runs each body at the ASM's attractors for
``duration_s`` (default 60 s) from several rotor start angles and fits, over t >= 10 s:

- heading_rate_deg_s: the slope of the unwrapped foot heading (a line fit),
- speed_mm_s: the path length of J over the window / its length,
- travel_deg: the direction of the net displacement in the robot's start frame
  (0 = forward, +-180 = backward).

``python -m hopper_sim.science.steering --out DIR [--duration 60] [--grid NAME=A,B ...]``
writes ``steering.csv`` (``COLUMNS``): one row per body, omega and start angle.
"""

from __future__ import annotations

import itertools
import math

import numpy as np

from hopper_sim.analysis.motion import heading_rate_fit
from hopper_sim.body.robot_params import RobotParams
from hopper_sim.launch.workers import worker_pool
from hopper_sim.science.calibration.body import body
from hopper_sim.science.calibration.statements import attractors_rad_s
from hopper_sim.science.constant_omega import run_constant

START_ANGLES_RAD = (0.0, math.pi / 2, math.pi)
FIT_FROM_S = 10.0
COLUMNS = ["body", "omega_rad_s", "start_angle_rad", "heading_rate_deg_s", "speed_mm_s",
           "travel_deg", "net_m", "unstable"]  # fmt: skip


def turning(row: dict) -> dict:
    """Heading rate (deg/s), speed (mm/s) and travel direction of one run, t >= 10 s."""
    t, xy, heading = row["times_s"], row["trajectory"], row["heading_rad"]
    keep = t >= FIT_FROM_S
    if row["unstable"] or keep.sum() < 10:
        return dict.fromkeys(("heading_rate_deg_s", "speed_mm_s", "travel_deg", "net_m"), math.nan)
    rate = heading_rate_fit(t, heading, FIT_FROM_S)
    t, xy = t[keep], xy[keep]
    path = np.sum(np.linalg.norm(np.diff(xy, axis=0), axis=1))
    net = xy[-1] - xy[0]
    return {
        "heading_rate_deg_s": math.degrees(rate),
        "speed_mm_s": 1e3 * path / (t[-1] - t[0]),
        "travel_deg": math.degrees(math.atan2(net[1], net[0])),
        "net_m": float(np.linalg.norm(net)),
    }


def _one(args) -> dict:
    label, params, omega, angle, duration_s = args
    row = run_constant(params, omega, duration_s, rotor_start_angle_rad=angle)
    return {"body": label, "omega_rad_s": omega, "start_angle_rad": angle,
            "unstable": int(row["unstable"]), **turning(row)}  # fmt: skip


def bodies(base: RobotParams, grid: dict[str, list[float]]) -> list[tuple[str, RobotParams]]:
    """Every combination of the grid's values (calibration names: motor_mass_kg and the
    robot.yaml values), the chosen body first."""
    out = [("chosen", base)]
    names = list(grid)
    if not names:  # the body alone (the product of no values is one empty combination)
        return out
    for values in itertools.product(*(grid[n] for n in names)):
        x = dict(zip(names, values, strict=True))
        out.append((",".join(f"{n}={v:g}" for n, v in x.items()), body(base, {}, x)))
    return out


def run(base: RobotParams, grid, duration_s: float, jobs: int) -> list[dict]:
    """Every body of ``grid`` at every attractor and start angle, ``jobs`` processes."""
    tasks = [(label, p, w, a, duration_s) for label, p in bodies(base, grid)
             for w in attractors_rad_s() for a in START_ANGLES_RAD]  # fmt: skip
    with worker_pool(jobs) as ex:
        return list(ex.map(_one, tasks))
