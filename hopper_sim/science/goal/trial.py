"""The goal approach of Sec. 4 on the physics core and the ASM core in one loop (no rclpy):
what the body identification scores candidates with.

A lockstep graph does, each control period k: the simulator reads d(t_k) and the goal's
bearing and publishes them (one GoalDistance); the ASM steps on them (dt = the stamps'
difference, the first step its YAML's ``control_dt_s``) and answers omega clipped to its
command range; the simulator applies it over [t_k, t_k + dt_c). ``asm_trial`` does the
same calls in the same order in one process, so a trial's distances, bearings and omegas
are the graph's bit for bit (tested against a composed lean trial's bag in
tests/graph/test_goal_approach.py), without messages, bags, figures or checks: 250 s of
sim time in the core's time alone.

``facing_rad`` is the reading of "facing in the positive x direction" (Sec. 4.1): the
angle from world +x to the body's +x (the forefoot side of the foot, Table 1's x) at
the start. The ground is isotropic, so a body turned by ``facing_rad`` behaves as the
body unturned with the goal turned by ``-facing_rad`` about the start: that is how it is
applied here and in the graph (the goal parameters), no physics change.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from hopper_asm.asm import Asm
from hopper_asm.asm_params import asm_config, asm_params
from hopper_sim.analysis.motion import heading_rate_fit
from hopper_sim.analysis.trial_metrics import TrialMetrics
from hopper_sim.body.robot_params import RobotParams
from hopper_sim.body.simulator import HopperSimulator
from hopper_sim.common.contract import Phase
from hopper_sim.common.paper import TRIAL_DURATION_S
from hopper_sim.nodes.sim_params import sim_config
from hopper_sim.science.calibration.statements import attractors_rad_s

PAPER_GOAL_M = (1.0, 1.0)  # Sec. 4.1
GAIT_LINE = ("rate_deg_s", "speed_mm_s", "travel_deg", "radius_m")  # gait_line's figures
SLOW_PROXIES = ("turn_deg", "heading_sd_deg", "speed_mm_s", "switches")  # proxies' slow_*
# the keys of ``proxies``, in its order
PROXY_KEYS = (*(f"fast_{k}" for k in GAIT_LINE), *(f"slow_{k}" for k in SLOW_PROXIES))


def facing_goal(facing_rad: float, goal_m: tuple[float, float] = PAPER_GOAL_M) -> tuple:
    """The goal (m) in the frame of a body that starts facing ``facing_rad`` from +x."""
    c, s = math.cos(facing_rad), math.sin(facing_rad)
    x, y = goal_m
    return (c * x + s * y, -s * x + c * y)


def lean_sim(goal_m: tuple[float, float], duration_s: float):
    """The sim node's configuration of a lean trial (config/streams_lean.yaml's rates:
    one tip sample a period, no body states or markers) with ``goal_m`` (m)."""
    return sim_config(
        goal_x_m=float(goal_m[0]), goal_y_m=float(goal_m[1]), duration_s=float(duration_s),
        tip_rate_hz=20.0, state_rate_hz=0.0, marker_rate_hz=0.0,
    )  # fmt: skip


@dataclass
class AsmTrial:
    """One trial's summary (the columns of summary.csv) and, on request, its path."""

    row: dict
    times_s: np.ndarray | None = None
    xy_m: np.ndarray | None = None
    heading_rad: np.ndarray | None = None
    omega_rad_s: np.ndarray | None = None  # the commands applied, one a period
    distance_m: np.ndarray | None = None  # the readings, one a period (the last one aside)
    bearing_rad: np.ndarray | None = None  # the bearing readings, as distance_m


def asm_trial(
    params: RobotParams,
    sigma: float,
    seed: int,
    duration_s: float = TRIAL_DURATION_S,
    goal_m: tuple[float, float] = PAPER_GOAL_M,
    asm_overrides: dict | None = None,
    keep_path: bool = False,
) -> AsmTrial:
    """One ASM trial of ``duration_s`` s (sim time) at noise ``sigma`` (Eq. 12's std)
    with noise seed ``seed``, goal ``goal_m`` (m, body start frame); ``asm_overrides``:
    asm_node.yaml parameters. The metrics are ``TrialMetrics``' (the recorder's)."""
    a = asm_params(**{"sigma": float(sigma), **(asm_overrides or {})})
    asm = Asm(asm_config(**{"sigma": float(sigma), **(asm_overrides or {})}), rng=int(seed))
    lo, hi = a["command_min_rad_s"], a["command_max_rad_s"]
    sim = HopperSimulator(params, lean_sim(goal_m, duration_s))
    metrics, path = TrialMetrics(), []
    last_ns = None
    try:
        while True:
            r = sim.reading()
            metrics.on_distance(r.stamp_ns, r.distance_m)
            if sim.phase is not Phase.RUNNING:
                metrics.on_status(sim.phase.value, r.stamp_ns)
                break
            dt = None if last_ns is None else (r.stamp_ns - last_ns) * 1e-9
            st = asm.step(r.distance_m, dt, r.bearing_rad)
            last_ns = r.stamp_ns
            metrics.on_basin(r.stamp_ns, st.basin)
            omega = min(max(st.omega_rad_s, lo), hi)
            if keep_path:
                path.append(
                    (r.time_s, *r.j_xyz[:2], r.heading_rad, omega, r.distance_m, r.bearing_rad)
                )
            sim.advance(omega)
    finally:
        sim.close()
    row = {
        "sigma": float(sigma), "seed": int(seed), "unstable": int(metrics.unstable),
        "mean_distance_m": metrics.mean_distance_m, "min_distance_m": metrics.min_distance_m,
        "final_distance_m": metrics.distance_m, "switches": metrics.switches,
        "min_distance_time_s": metrics.min_distance_time_s,
    }  # fmt: skip
    if not keep_path:
        return AsmTrial(row)
    p = np.array(path)
    return AsmTrial(row, p[:, 0], p[:, 1:3], np.unwrap(p[:, 3]), p[:, 4], p[:, 5], p[:, 6])


def constant_run(params: RobotParams, omega: float, duration_s: float) -> dict:
    """A constant-omega run (no controller): times (s), J's path (m), unwrapped heading."""
    sim = HopperSimulator(params, lean_sim(PAPER_GOAL_M, duration_s))
    t, xy, h = [], [], []
    try:
        while True:
            r = sim.reading()
            t.append(r.time_s)
            xy.append(r.j_xyz[:2].copy())
            h.append(r.heading_rad)
            if sim.phase is not Phase.RUNNING:
                break
            sim.advance(omega)
        unstable = sim.phase is Phase.UNSTABLE
    finally:
        sim.close()
    return {"t": np.array(t), "xy": np.array(xy), "heading": np.unwrap(h), "unstable": unstable}


def _speed_m_s(t: np.ndarray, xy: np.ndarray, every_s: float = 1.0) -> float:
    """J's speed (m/s): its path sampled every ``every_s`` s (Eq. 11's D per 1 s; the
    control-rate path adds the hop's own wobble, ~75 mm/s at the fast attractor against
    ~30 net)."""
    n = max(1, round(every_s / float(np.median(np.diff(t)))))
    xy = xy[::n]
    return float(np.sum(np.linalg.norm(np.diff(xy, axis=0), axis=1))) / (t[::n][-1] - t[0])


def gait_line(run: dict, from_s: float) -> dict:
    """A run's heading rate (deg/s), speed of J (mm/s, net over path time), direction of
    travel in the start frame (deg, 0 = the body's +x) and turn radius (m) from t >= from_s."""
    t, xy = run["t"], run["xy"]
    keep = t >= from_s
    if run["unstable"] or keep.sum() < 10:
        return dict.fromkeys(GAIT_LINE, math.nan)
    rate = heading_rate_fit(t, run["heading"], from_s)
    t, xy = t[keep], xy[keep]
    net = xy[-1] - xy[0]
    speed = _speed_m_s(t, xy)
    figures = (math.degrees(rate), 1e3 * speed, math.degrees(math.atan2(net[1], net[0])),
               speed / abs(rate) if rate else math.inf)  # fmt: skip
    return dict(zip(GAIT_LINE, figures, strict=True))


def proxies(params: RobotParams, seed: int, fast_s: float = 60.0, slow_s: float = 50.0) -> dict:
    """The screen's cheap figures of one body (a few seconds of core time):

    - ``fast_*``: the fast attractor (the ASM's) held ``fast_s`` s, fitted from 10 s on
      (``gait_line``): its direction of travel in the start frame and its turn radius;
    - ``slow_*``: the ASM at sigma 50 for ``slow_s`` s (omega fluctuating in the first
      well, Fig. 8a), noise seed ``seed``: the heading's net change and its standard
      deviation over the run (deg), the speed of J (mm/s) and the switches.
    """
    fast = gait_line(constant_run(params, attractors_rad_s()[1], fast_s), 10.0)
    slow = asm_trial(params, 50.0, seed, slow_s, keep_path=True)
    h = np.degrees(slow.heading_rad - slow.heading_rad[0])
    figures = (float(h[-1]), float(np.std(h)), 1e3 * _speed_m_s(slow.times_s, slow.xy_m),
               slow.row["switches"])  # fmt: skip
    return {
        **{f"fast_{k}": v for k, v in fast.items()},
        **{f"slow_{k}": v for k, v in zip(SLOW_PROXIES, figures, strict=True)},
    }
