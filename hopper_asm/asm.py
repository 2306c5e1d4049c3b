"""Attractor selection mechanism (paper Eqs. 1, 12-14), no rclpy.

    d omega/dt = -dU/domega(omega) * A(t) + eps(t)

Noise models:
- ``held`` (default): eps is a new N(0, sigma^2) sample each control period dt_c, held
  over it; the drift is integrated over the period with adaptive explicit midpoint
  steps (h * A * |U''| <= STEP_STIFFNESS), stable where explicit Euler at dt_c is not
  (dt_c * U''(a_i) * A ~ 16 for the paper's values). The ASM then sees a coloured noise of
  correlation time dt_c: per period omega moves by about sigma * dt_c from the noise.
- ``white``: Euler-Maruyama for white noise of intensity sigma: the drift is integrated as
  above and sigma * sqrt(dt_c) * N(0, 1) is added at the end of the period; omega jumps
  by sigma * sqrt(dt_c) per period, sqrt(1/dt_c) ~ 4.5x more than ``held``: the wells
  are left far more often (docs/paper.md, "ASM noise").
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass

import numpy as np

from hopper_asm.activity import Activity, Bearing, Constant, KOverD, Progress
from hopper_asm.native_flow import native_flow
from hopper_asm.potential import Potential, horner_source

STIFF_RELAX = 60.0  # stiffness * remaining time above which omega has relaxed
STEP_STIFFNESS = 0.25  # the bound of h A |U''| in one substep (stable, accurate midpoint)
MAX_MOVE_RAD_S = 0.5  # largest change of omega in one substep
MAX_SUBSTEPS = 200_000  # guard; a period takes ~60 at d = 1.41 m, ~180 at 0.5 m


def midpoint_flow(potential: Potential):
    """``integrate(w, a, eps, dt) -> (w, stiff)``: dw/dt = -U'(w) a + eps over ``dt`` s
    from ``w`` rad/s (``a`` the activity, ``eps`` rad/s^2 the held noise) by adaptive
    explicit midpoint steps; ``stiff``: the rest of the period is so stiff that it relaxes
    omega onto the rest point ahead of it, to within exp(-STIFF_RELAX) (a 1-D flow is
    monotone and never passes a zero of its rate), which the caller then solves for
    (``Asm._rest_point``) instead of stepping. Each step is bounded by the local
    stiffness (h A |U''| <= ``STEP_STIFFNESS``) and by how far omega may move in it
    (``MAX_MOVE_RAD_S``), so that a large held noise cannot carry it past an inflection
    in one step.

    Generated with U' and U'' written out (``horner_source``) and min() as two
    comparisons: the same operations in the same order as calling the potential's
    functions (the same bits, tested), without three calls and a min() a substep. A
    period takes ~60 substeps at the start's distance (1.41 m), ~180 at 0.5 m (A = k/d
    stiffens the wells), and relaxes in a few below ~0.3 m: 60 -> 51 us a period, a
    composed trial's largest cost beside the physics and the recorder."""
    source = [
        "def integrate(w, a, eps, dt):",
        "    t = 0.0",
        "    for _ in range(MAX_SUBSTEPS):",
        "        if t >= dt:",
        "            return w, False",
        *horner_source(potential.d2u, "w", "c", 8),
        "        stiffness = a * abs(c) + 1e-12",
        "        if stiffness * (dt - t) > STIFF_RELAX:",
        "            return w, True",
        *horner_source(potential.du, "w", "g", 8),
        "        f = -g * a + eps",
        "        h = dt - t",
        "        x = STEP_STIFFNESS / stiffness",
        "        if x < h:",
        "            h = x",
        "        x = MAX_MOVE_RAD_S / (abs(f) + 1e-12)",
        "        if x < h:",
        "            h = x",
        "        mid = w + 0.5 * h * f",
        *horner_source(potential.du, "mid", "g", 8),
        "        w = w + h * (-g * a + eps)",
        "        t += h",
        "    raise RuntimeError('ASM integrator did not finish the period')",
    ]
    scope = {"MAX_SUBSTEPS": MAX_SUBSTEPS, "STIFF_RELAX": STIFF_RELAX,
             "STEP_STIFFNESS": STEP_STIFFNESS, "MAX_MOVE_RAD_S": MAX_MOVE_RAD_S}  # fmt: skip
    exec("\n".join(source), scope)  # noqa: S102 - built from the potential's floats
    return scope["integrate"]


def native_midpoint_flow(potential: Potential, max_substeps: int = MAX_SUBSTEPS):
    """``midpoint_flow(potential)``'s integrator in C (``native_flow``: the same bits,
    ~5x faster), or None where it is not built."""
    return native_flow(
        [float(c) for c in potential.du], [float(c) for c in potential.d2u],
        STIFF_RELAX, STEP_STIFFNESS, MAX_MOVE_RAD_S, max_substeps,
    )  # fmt: skip


def flow(potential: Potential):
    """The integrator in C where it is built, the generated Python otherwise."""
    return native_midpoint_flow(potential) or midpoint_flow(potential)


class Initial(enum.Enum):
    """Where omega starts (asm_node.yaml ``initial``): the bottom of an attractor."""

    FIRST = "first"
    SECOND = "second"
    RANDOM = "random"  # one of the attractors, drawn from the noise's generator


class NoiseModel(enum.Enum):
    """How eps(t) enters (asm_node.yaml ``noise_model``; the module's docstring)."""

    HELD = "held"
    WHITE = "white"


def _option(kind: type[enum.Enum], value, what: str):
    """``value`` (a string or a member) as a member of ``kind``; ValueError naming ``what``
    and the allowed strings."""
    try:
        return kind(value)
    except ValueError:
        allowed = " or ".join(str(k.value) for k in kind)
        raise ValueError(f"{what} must be {allowed}, got {value!r}") from None


def _number(x) -> bool:
    """A finite int or float (a bool is not a reading)."""
    return isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x)


def _activity(cfg: AsmConfig):
    """The activity function ``cfg`` names (activity.py), with its parameters."""
    kind = _option(Activity, cfg.activity, "activity")
    if kind is Activity.K_OVER_D:
        return KOverD(cfg.k, cfg.d_floor_m)
    if kind is Activity.PROGRESS:
        return Progress(cfg.k, cfg.progress_v_ref_m_s, cfg.progress_tau_s, cfg.progress_a_min)
    if kind is Activity.CONSTANT:
        return Constant(cfg.k, cfg.d_floor_m, cfg.constant_a)
    return Bearing(
        cfg.k, cfg.bearing_a_min, cfg.bearing_heading_offset_rad, len(cfg.attractors_rad_s)
    )


class InvalidReading(ValueError):
    """The reading cannot be used: a distance NaN, infinite or negative, or, where the
    activity uses it, a bearing missing or not finite."""


@dataclass(frozen=True)
class AsmConfig:
    """The ASM's values. No defaults here: they come from the node's parameter file
    (``hopper_asm/config/asm_node.yaml``; the control period the simulator's,
    ``contract.ASM_FROM_SIM``; see ``asm_params.asm_config``)."""

    sigma: float  # Eq. 12's noise level in the paper's units (Sec. 4.2: 50, 100, 150, 200)
    noise_gain: float  # eps ~ N(0, (noise_gain * sigma)^2): the paper's unit of sigma, identified
    k: float  # Eq. 14
    attractors_rad_s: tuple[float, ...]  # Eq. 13
    initial: Initial
    noise_model: NoiseModel
    activity: Activity
    d_floor_m: float  # the paper's guard against d = 0
    dt_s: float  # control period (Sec. 4.1)
    progress_v_ref_m_s: float
    progress_tau_s: float
    progress_a_min: float
    bearing_a_min: float  # activity 'bearing': A / k facing away from the goal
    bearing_heading_offset_rad: tuple[float, ...]  # 'bearing': each gait's travel direction
    constant_a: float  # activity 'constant': A held at this value; 0: the start's k / d

    @classmethod
    def from_params(cls, p: dict) -> AsmConfig:
        """From the ASM node's validated parameters."""
        return cls(
            sigma=p["sigma"],
            noise_gain=p["noise_gain"],
            k=p["k"],
            attractors_rad_s=tuple(p["attractors_rad_s"]),
            initial=Initial(p["initial"]),
            noise_model=NoiseModel(p["noise_model"]),
            activity=Activity(p["activity"]),
            d_floor_m=p["d_floor_m"],
            dt_s=p["control_dt_s"],
            progress_v_ref_m_s=p["progress_v_ref_m_s"],
            progress_tau_s=p["progress_tau_s"],
            progress_a_min=p["progress_a_min"],
            bearing_a_min=p["bearing_a_min"],
            bearing_heading_offset_rad=tuple(p["bearing_heading_offset_rad"]),
            constant_a=p["constant_a"],
        )


@dataclass
class AsmStep:
    omega_rad_s: float
    activity: float
    noise: float
    drift: float
    basin: int


def make_rng(seed: int | np.random.Generator | None) -> np.random.Generator:
    return seed if isinstance(seed, np.random.Generator) else np.random.default_rng(seed)


class Asm:
    def __init__(self, cfg: AsmConfig, rng: int | np.random.Generator | None = 0):
        if cfg.sigma < 0 or not math.isfinite(cfg.sigma):
            raise ValueError(f"sigma must be finite and >= 0, got {cfg.sigma}")
        if cfg.noise_gain < 0 or not math.isfinite(cfg.noise_gain):
            raise ValueError(f"noise_gain must be finite and >= 0, got {cfg.noise_gain}")
        # eps's standard deviation in rad/s^2: Eq. 12 does not fix the unit of its sigma
        # (docs/paper.md, "The noise scale"); the gain is identified on Fig. 8's ladder.
        self.noise_std = cfg.noise_gain * cfg.sigma
        self.cfg = cfg
        self.potential = Potential(list(cfg.attractors_rad_s))
        self._flow = flow(self.potential)
        self.rng = make_rng(rng)
        a = self.potential.attractors
        initial = _option(Initial, cfg.initial, "initial")
        if initial is Initial.FIRST:
            self.omega = float(a[0])
        elif initial is Initial.SECOND:
            if len(a) < 2:
                raise ValueError("initial 'second' needs two attractors")
            self.omega = float(a[1])
        else:
            self.omega = float(a[self.rng.integers(len(a))])
        self.noise_model = _option(NoiseModel, cfg.noise_model, "noise_model")
        self.activity = _activity(cfg)

    def step(
        self, d_m: float, dt_s: float | None = None, bearing_rad: float | None = None
    ) -> AsmStep:
        """One control period with distance reading ``d_m`` and bearing ``bearing_rad``
        (GoalDistance's: from the body's heading to the goal; only activity 'bearing'
        reads it); returns the new omega."""
        if not _number(d_m) or d_m < 0:
            raise InvalidReading(f"goal distance {d_m!r} m is not a finite number >= 0")
        dt = self.cfg.dt_s if dt_s is None else float(dt_s)
        if not (math.isfinite(dt) and dt > 0):
            raise InvalidReading(f"time step {dt_s!r} s is not a finite number > 0")
        if self.activity.uses_bearing:
            if not _number(bearing_rad):
                raise InvalidReading(f"bearing {bearing_rad!r} rad is not a finite number")
            bearing_rad = float(bearing_rad)
            # the gait the reading was taken in: the basin omega is in
            a = self.activity(float(d_m), dt, bearing_rad, self.potential.basin(self.omega))
        else:
            a = self.activity(float(d_m), dt)
        drift0 = -self.potential.gradient(self.omega) * a
        sigma = self.noise_std
        if self.noise_model is NoiseModel.HELD:
            eps = float(self.rng.normal(0.0, sigma)) if sigma > 0 else 0.0
            w = self._integrate(self.omega, a, eps, dt)
        else:
            xi = float(self.rng.normal()) if sigma > 0 else 0.0
            eps = sigma * xi / math.sqrt(dt)  # equivalent mean rate over the period
            w = self._integrate(self.omega, a, 0.0, dt) + sigma * math.sqrt(dt) * xi
        self.omega = w
        return AsmStep(w, a, eps, drift0, self.potential.basin(w))

    def _integrate(self, w: float, a: float, eps: float, dt: float) -> float:
        """Integrate dw/dt = -U'(w) a + eps over dt (``midpoint_flow``)."""
        w, stiff = self._flow(w, a, eps, dt)
        return self._rest_point(w, a, eps) if stiff else w

    def _rest_point(self, w: float, a: float, eps: float) -> float:
        """The first zero of -U'(x) a + eps from ``w`` in the direction the flow moves."""

        def rate(x: float) -> float:
            return -self.potential.gradient(x) * a + eps

        r0 = rate(w)
        if r0 == 0.0:
            return w
        step = math.copysign(1.0, r0)
        lo = w
        hi = w + step
        while rate(hi) * r0 > 0:
            lo, hi = hi, hi + step
            step *= 2.0
        # Imported here: scipy.optimize was 0.43 s of a controller's 0.53 s of imports,
        # and no step of the 8 campaign trials timed was stiff enough to need it.
        from scipy.optimize import brentq

        return float(brentq(rate, min(lo, hi), max(lo, hi), xtol=1e-12))
