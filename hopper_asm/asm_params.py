"""Parameter specifications of the controller nodes (values: config/*.yaml)."""

import math

from hopper_asm.activity import Activity
from hopper_asm.asm import AsmConfig, Initial, NoiseModel
from hopper_sim.common.param_spec import Spec, role_params, values

ASM_SPECS = [
    Spec("sigma", float, 0.0, 1e4, unit="rad/s^2", help="eps has std noise_gain * sigma"),
    Spec("noise_gain", float, 0.0, 10.0, help="eps ~ N(0, (noise_gain * sigma)^2)"),
    Spec("k", float, 1e-9, 1e6, unit="m"),
    Spec("attractors_rad_s", list, -1e3, 1e3, length=(1, 16), unit="rad/s"),
    Spec("initial", str, choices=values(Initial)),
    Spec("noise_model", str, choices=values(NoiseModel)),
    Spec("activity", str, choices=values(Activity)),
    Spec("d_floor_m", float, 1e-9, 10.0, unit="m"),
    Spec("control_dt_s", float, 1e-4, 10.0, unit="s"),
    Spec("seed", int, 0, 2**63 - 1),
    Spec("progress_v_ref_m_s", float, 1e-6, 10.0, unit="m/s"),
    Spec("progress_tau_s", float, 1e-3, 1e3, unit="s"),
    Spec("progress_a_min", float, 0.0, 1e3),
    # activity 'bearing' (Sec. 5): A = k (a_min + (1 - a_min) (1 + cos beta) / 2); a_min = 1
    # is a constant A = k (no bearing information), the offsets directions in the body frame
    Spec("bearing_a_min", float, 0.0, 1.0, help="A / k facing away from the goal"),
    Spec(
        "bearing_heading_offset_rad",
        list,
        -math.pi,
        math.pi,
        length=(1, 16),
        unit="rad",
        help="each attractor's direction of travel from the body's +x (one value: all)",
    ),
    # activity 'constant' (the control, no sensing): A held at this value; 0 = k / d of the
    # first reading, the start's
    Spec("constant_a", float, 0.0, 1e6, help="A held by activity 'constant' (0: the start's k/d)"),
    Spec("command_min_rad_s", float, -1e3, 1e3, unit="rad/s"),
    Spec("command_max_rad_s", float, -1e3, 1e3, unit="rad/s"),
]

CONSTANT_SPECS = [Spec("omega_rad_s", float, -1e3, 1e3, unit="rad/s")]


def asm_params(**overrides) -> dict:
    """The ASM node's validated parameters: config/asm_node.yaml (the values it shares
    from sim_node.yaml) with ``overrides``."""
    return role_params("asm", ASM_SPECS, overrides)


def control_overrides(asm: dict | None, start_distance_m: float) -> dict:
    """The control of a trial whose ASM has overrides ``asm``: the same ASM and noise with
    A held at k / d0 (activity ``constant``; d0 = ``start_distance_m``, the goal's distance
    from the start, m): no sensing, the paper's A at the start."""
    k = asm_params(**(asm or {}))["k"]
    return {**(asm or {}), "activity": "constant", "constant_a": k / start_distance_m}


def asm_config(**overrides) -> AsmConfig:
    """An ``AsmConfig`` from config/asm_node.yaml with ``overrides`` (parameter names)."""
    return AsmConfig.from_params(asm_params(**overrides))
