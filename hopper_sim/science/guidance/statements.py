"""Fig. 8a and 8b's words as statements on a body (``config/guidance.yaml``
``statements``, fixed before any run they steer): what a run-and-tumble body needs, and
the body's screen before a guidance measurement.

- ``slow_wander`` (Fig. 8a): at sigma 50 omega stays in the first well and "the robot
  explores ... while changing its directions randomly": the net heading change spreads
  across trials, and within a trial the heading turns both ways.
- ``slow_turns`` (Sec. 3.2, Fig. 8a): the slow gait "changes its direction": held at the
  slow attractor, its heading turns at least the calibration's rate (2 deg/s).
- ``fast_straight`` (Sec. 3.2, Fig. 8b): the fast gait "keeps its direction": held at the
  fast attractor, its turn radius is well above the start distance.
- ``starts_8b`` (Fig. 8b): at sigma 100 some trials reach the second well, clearly away
  from the noise band's edge: the share is read off a measurement's feedback trials.
"""

from __future__ import annotations

import numpy as np

from hopper_asm.asm_params import asm_params
from hopper_sim.body.robot_params import RobotParams
from hopper_sim.common.seeds import trial_seed
from hopper_sim.science.goal.trial import asm_trial, constant_run, gait_line


def turns_deg(t_s: np.ndarray, heading_rad: np.ndarray, smooth_s: float) -> tuple:
    """A heading's net change, its largest rise above a running minimum and its largest
    fall below a running maximum (deg), after a moving average over ``smooth_s`` s (the
    hop's own wobble of the heading is not a turn)."""
    h = np.degrees(np.unwrap(heading_rad) - heading_rad[0])
    n = max(1, round(smooth_s / float(np.median(np.diff(t_s)))))
    if len(h) > n:
        h = np.convolve(h, np.ones(n) / n, mode="valid")
    rise = float(np.max(h - np.minimum.accumulate(h)))
    fall = float(np.max(np.maximum.accumulate(h) - h))
    return float(h[-1] - h[0]), rise, fall


def slow_trial(params: RobotParams, st: dict, seed: int, asm: dict) -> dict:
    """One sigma-50 run of ``st`` (``statements.slow_wander``) with noise ``seed``: its
    turns (``turns_deg``), speed (mm/s) and switches."""
    tr = asm_trial(params, st["sigma"], seed, st["duration_s"], asm_overrides=asm, keep_path=True)
    net, rise, fall = turns_deg(tr.times_s, tr.heading_rad, st["smooth_s"])
    path = np.linalg.norm(tr.xy_m[-1] - tr.xy_m[0])
    return {"net_deg": net, "rise_deg": rise, "fall_deg": fall, "switches": tr.row["switches"],
            "speed_mm_s": 1e3 * float(path) / st["duration_s"]}  # fmt: skip


def slow_wander(runs: list[dict], st: dict) -> dict:
    """The statement on ``runs`` (``slow_trial``'s): the spread of the net change across
    trials (deg), the share turning both ways, and whether both pass."""
    net = np.array([r["net_deg"] for r in runs])
    both = np.mean([min(r["rise_deg"], r["fall_deg"]) >= st["turn_min_deg"] for r in runs])
    spread = float(net.std(ddof=1))
    return {
        "slow_spread_deg": spread,
        "slow_both_ways_share": float(both),
        "slow_mean_net_deg": float(net.mean()),
        "slow_wander_holds": bool(
            spread >= st["spread_min_deg"] and both >= st["both_ways_min_share"]
        ),
    }


def fast_straight(params: RobotParams, st: dict, asm: dict) -> dict:
    """The fast attractor held ``st['duration_s']`` s: heading rate (deg/s), speed
    (mm/s), turn radius (m) and whether the radius is at least ``radius_min_m``."""
    fast = float(asm_params(**asm)["attractors_rad_s"][-1])
    g = gait_line(constant_run(params, fast, st["duration_s"]), 10.0)
    radius = float(g["radius_m"])
    return {
        "fast_rate_deg_s": g["rate_deg_s"],
        "fast_speed_mm_s": g["speed_mm_s"],
        "fast_radius_m": radius,
        "fast_straight_holds": bool(radius >= st["radius_min_m"]),
    }


def slow_turns(params: RobotParams, st: dict, asm: dict, rate_min_deg_s: float) -> dict:
    """The slow attractor held ``st['duration_s']`` s: its heading rate (deg/s), speed
    (mm/s) and whether the heading turns at least ``rate_min_deg_s`` either way (the
    tumble of a run and tumble: time in the slow gait turns the next run's heading)."""
    slow = float(asm_params(**asm)["attractors_rad_s"][0])
    g = gait_line(constant_run(params, slow, st["duration_s"]), 10.0)
    rate = float(g["rate_deg_s"])
    return {"slow_rate_deg_s": rate, "slow_speed_mm_s": g["speed_mm_s"],
            "slow_turns_holds": bool(abs(rate) >= rate_min_deg_s)}  # fmt: skip


def slow_runs(params: RobotParams, sw: dict, asm: dict) -> list[dict]:
    """``slow_trial`` of each of Fig. 8a's trials (``sw``: ``statements.slow_wander``)."""
    return [slow_trial(params, sw, trial_seed(sw["sigma"], t), asm) for t in sw["trials"]]


def screen_task(params: RobotParams, cfg: dict, asm: dict | None = None) -> dict:
    """Both body statements of one body (a worker task: ~20 s of one core)."""
    st = cfg["statements"]
    runs = slow_runs(params, st["slow_wander"], asm or {})
    return {**slow_wander(runs, st["slow_wander"]),
            **fast_straight(params, st["fast_straight"], asm or {})}  # fmt: skip


def wander_task(params: RobotParams, cfg: dict, asm: dict) -> dict:
    """Fig. 8a's wander of one body (a worker task: ~17 s of one core), with the runs'
    median switches (0: omega stayed in the first well, as Fig. 8a's sigma 50 has it)."""
    sw = cfg["statements"]["slow_wander"]
    runs = slow_runs(params, sw, asm)
    return {**slow_wander(runs, sw),
            "slow_switches_median": float(np.median([r["switches"] for r in runs]))}  # fmt: skip


def starts_8b(switches: list[int], st: dict) -> dict:
    """The share of trials at sigma ``st['sigma']`` that reached the second well (a switch
    at least) and whether it lies in ``st['share']``."""
    share = float(np.mean([s > 0 for s in switches])) if switches else float("nan")
    lo, hi = st["share"]
    return {"starts_8b_share": share, "starts_8b_holds": bool(lo <= share <= hi)}
