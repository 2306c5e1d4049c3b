"""One trial of the hopper: physics, control periods, the goal-distance sensor and the
trial's end (no rclpy). The sim node and the batch tools drive this class.

Time: the physics advances in fixed steps dt_p; the controller acts every control
period dt_c = n * dt_p (the paper's average sample time, 0.05 s). Step k starts at
t_k = k * dt_c: the sensor reads d(t_k), the command for step k is held over
[t_k, t_k + dt_c). Before t = 0 the robot settles with the rotor off: gravity ramped from 0 to g
over ``gravity_ramp_s``, then ``settle_s`` at full g (quasi-static, see HopperPhysics.settle).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np

from hopper_sim.body.body_state import BodyFrames, BodyState
from hopper_sim.body.native_step import PhysicsStep
from hopper_sim.body.physics import HopperPhysics
from hopper_sim.body.robot_params import RobotParams
from hopper_sim.common.contract import Phase
from hopper_sim.common.param_spec import ParameterError


@dataclass(frozen=True)
class SimConfig:
    """One trial's timing, goal and limits. The values come from the sim node's parameter
    file (``config/sim_node.yaml``, see ``nodes.sim_params.sim_config``); no defaults here,
    so that none can disagree with it.

    physics_dt_s (s), control_dt_s (s, Sec. 4.1), duration_s (s), goal_x_m / goal_y_m (m),
    tip_rate_hz (Hz), state_rate_hz (Hz: joint states and frames, 0 = none; a whole
    divisor of tip_rate_hz), gravity_ramp_s and settle_s (s, before t = 0),
    omega_max_rad_s (rad/s: the largest |omega| the physics is ever given),
    physics_step (``PhysicsStep``, native or python: where a step's forces are computed; the same
    trajectory bit for bit, see ``body.native_step``), marker_rate_hz (Hz: the tip samples
    that carry the links' poses for the body markers, every nearest whole number of them;
    0 = none).
    """

    physics_dt_s: float
    control_dt_s: float
    duration_s: float
    goal_x_m: float
    goal_y_m: float
    tip_rate_hz: float
    state_rate_hz: float
    gravity_ramp_s: float
    settle_s: float
    omega_max_rad_s: float
    physics_step: PhysicsStep
    marker_rate_hz: float

    @classmethod
    def from_params(cls, p: dict) -> SimConfig:
        """From the sim node's validated parameters."""
        cfg = cls(
            physics_dt_s=p["physics_dt_s"],
            control_dt_s=p["control_dt_s"],
            duration_s=p["duration_s"],
            goal_x_m=p["goal_x_m"],
            goal_y_m=p["goal_y_m"],
            tip_rate_hz=p["tip_rate_hz"],
            state_rate_hz=p["state_rate_hz"],
            gravity_ramp_s=p["gravity_ramp_s"],
            settle_s=p["settle_s"],
            omega_max_rad_s=max(abs(p["omega_min_rad_s"]), abs(p["omega_max_rad_s"])),
            physics_step=PhysicsStep(p["physics_step"]),
            marker_rate_hz=p["marker_rate_hz"],
        )
        cfg.steps_per_control()
        cfg.steps_per_tip_sample()
        cfg.tip_samples_per_state()
        return cfg

    def steps_per_control(self) -> int:
        return _whole(self.control_dt_s / self.physics_dt_s, "control_dt_s", "physics_dt_s")

    def steps_per_tip_sample(self) -> int:
        return _whole(1.0 / (self.tip_rate_hz * self.physics_dt_s), "tip_rate_hz", "physics_dt_s")

    def tip_samples_per_state(self) -> int:
        """Tip samples per body state (0: no body states)."""
        if not self.state_rate_hz:
            return 0
        return _whole(self.tip_rate_hz / self.state_rate_hz, "tip_rate_hz", "state_rate_hz")

    def tip_samples_per_marker(self) -> int:
        """Tip samples per marker array (0: no markers); the nearest whole number, so the
        marker rate is approximate (docs/contract.md: ~25 Hz)."""
        if not self.marker_rate_hz:
            return 0
        return max(1, round(self.tip_rate_hz / self.marker_rate_hz))


def _whole(ratio: float, a: str, b: str) -> int:
    n = round(ratio)
    if n < 1 or abs(ratio - n) > 1e-9 * max(1.0, ratio):
        raise ParameterError(f"parameter '{a}' must be a whole multiple of '{b}' (ratio {ratio:g})")
    return n


@dataclass
class Reading:
    """What the sensors and the observers see at the start of control step k."""

    step: int
    time_s: float
    stamp_ns: int
    distance_m: float
    j_xyz: np.ndarray  # beam-foot connection point, world (m)
    heading_rad: float
    bearing_rad: float  # goal_bearing_rad: the goal seen from the heading


def goal_bearing_rad(dx_m: float, dy_m: float, heading_rad: float) -> float:
    """The bearing sensor (Sec. 5's "aware of its orientation toward the goal"): the
    angle from the heading ``heading_rad`` to the goal direction (``dx_m``, ``dy_m``)
    (world, from J), counter-clockwise, in (-pi, pi]. At the goal itself (d = 0) the
    direction is undefined: 0, facing it."""
    if dx_m == 0.0 and dy_m == 0.0:
        return 0.0
    b = math.remainder(math.atan2(dy_m, dx_m) - heading_rad, math.tau)  # [-pi, pi]
    return b + math.tau if b <= -math.pi else b


@dataclass
class TipSample:
    time_s: float
    stamp_ns: int
    position: np.ndarray
    velocity: np.ndarray
    acceleration: np.ndarray
    body: BodyState | None = None  # every tip_samples_per_state()-th sample
    # every tip_samples_per_marker()-th sample: HopperPhysics.link_poses() at this instant
    poses: list | None = None


class HopperSimulator:
    def __init__(self, params: RobotParams, cfg: SimConfig, rotor_start_angle_rad: float = 0.0):
        """``rotor_start_angle_rad``: the eccentric mass's angle before the settle (a start
        state; the calibration scores bodies from two of them)."""
        self.params, self.cfg = params, cfg
        self.n_control = cfg.steps_per_control()
        self.n_tip = cfg.steps_per_tip_sample()
        if self.n_control % self.n_tip:
            raise ParameterError(
                "parameter 'tip_rate_hz' must give a whole number of tip samples per control period"
            )
        self.physics = HopperPhysics(
            params,
            cfg.physics_dt_s,
            rotor_start_angle_rad=rotor_start_angle_rad,
            physics_step=PhysicsStep(cfg.physics_step),
        )
        t0 = time.perf_counter()
        if not self.physics.settle(cfg.gravity_ramp_s, cfg.settle_s):
            self.physics.close()  # its PyBullet client: a long-lived worker runs on
            raise RuntimeError(f"robot unstable while settling: {self.physics.instability}")
        # wall s of the settle, before t = 0: a campaign's breakdown of its time
        self.settle_wall_s = time.perf_counter() - t0
        self._t0_steps = self.physics.step_count
        self.frames = BodyFrames(self.physics)
        self._state_every = cfg.tip_samples_per_state()
        self._marker_every = cfg.tip_samples_per_marker()
        self._tip_count = 0
        self.step = 0
        self.omega_rad_s = 0.0
        self._last_tip_v = self.physics.tip_state()[1]
        self.phase = Phase.RUNNING
        self.reason = ""

    # ------------------------------------------------------------------ time
    def time_s(self) -> float:
        return (self.physics.step_count - self._t0_steps) * self.cfg.physics_dt_s

    def stamp_ns(self) -> int:
        """Sim time as integer nanoseconds, exact: counted in physics steps."""
        return (self.physics.step_count - self._t0_steps) * round(self.cfg.physics_dt_s * 1e9)

    @property
    def total_steps(self) -> int:
        return round(self.cfg.duration_s / self.cfg.control_dt_s)

    # ------------------------------------------------------------------ sensing
    def reading(self) -> Reading:
        j, heading = self.physics.connection_point()
        dx, dy = self.cfg.goal_x_m - float(j[0]), self.cfg.goal_y_m - float(j[1])
        d = math.hypot(dx, dy)
        bearing = goal_bearing_rad(dx, dy, heading)
        return Reading(self.step, self.time_s(), self.stamp_ns(), d, j, heading, bearing)

    # ------------------------------------------------------------------ acting
    def _body_now(self, stamp_ns: int) -> tuple[BodyState | None, list | None]:
        """The body state and the link poses this tip sample carries (each at its rate):
        the links are read once when both are due."""
        n = self._tip_count
        state = bool(self._state_every) and n % self._state_every == 0
        marker = bool(self._marker_every) and n % self._marker_every == 0
        if not (state or marker):
            return None, None
        poses = self.physics.link_poses()
        body = self.frames.capture(stamp_ns, poses) if state else None
        return body, (poses if marker else None)

    def advance(self, omega_rad_s: float) -> list[TipSample]:
        """Hold ``omega_rad_s`` over one control period; return the tip samples taken.

        The caller validates the command; this only refuses what would break physics.
        """
        if self.phase is not Phase.RUNNING:
            raise RuntimeError(f"trial is over ({self.phase.name.lower()})")
        if not math.isfinite(omega_rad_s) or abs(omega_rad_s) > self.cfg.omega_max_rad_s:
            raise ValueError(f"omega {omega_rad_s!r} outside +-{self.cfg.omega_max_rad_s} rad/s")
        self.omega_rad_s = float(omega_rad_s)
        self.physics.set_rotor_omega(self.omega_rad_s)
        samples = []
        dt_sample = self.n_tip * self.cfg.physics_dt_s
        for _ in range(self.n_control // self.n_tip):
            ok = self.physics.step(self.n_tip)
            pos, vel = self.physics.tip_state()
            stamp = self.stamp_ns()
            self._tip_count += 1
            body, poses = self._body_now(stamp)
            acc = (vel - self._last_tip_v) / dt_sample
            samples.append(TipSample(self.time_s(), stamp, pos, vel, acc, body, poses))
            self._last_tip_v = vel
            if not ok:
                inst = self.physics.instability
                self.phase = Phase.UNSTABLE
                self.reason = f"{inst.link} touched the ground at t = {self.time_s():.3f} s"
                break
        self.step += 1
        if self.phase is Phase.RUNNING and self.step >= self.total_steps:
            self.phase = Phase.FINISHED
            self.reason = f"duration {self.cfg.duration_s:g} s reached"
        return samples

    def close(self) -> None:
        self.physics.close()
