"""The robot's parameters (paper Tables 1 and 2 plus the documented assumptions), loaded
and validated from ``config/robot.yaml``."""

from __future__ import annotations

from dataclasses import dataclass, fields
from pathlib import Path

import yaml

from hopper_sim.common.param_spec import ParameterError, Spec, validate

DEFAULT_ROBOT_YAML = Path(__file__).resolve().parents[1] / "config" / "robot.yaml"

_POS = 1e-9  # strictly positive lower bound
ROBOT_SPECS = [
    Spec("l_o_m", float, _POS, 1.0, unit="m"),
    Spec("l_r_m", float, _POS, 0.5, unit="m"),
    Spec("l_b1_m", float, _POS, 2.0, unit="m"),
    Spec("l_b2_m", float, _POS, 2.0, unit="m"),
    Spec("l_b3_m", float, 0.0, 2.0, unit="m"),
    Spec("l_y_m", list, _POS, 1.0, length=(4, 4), unit="m"),
    Spec("alpha_p_rad", list, 0.0, 3.1416, length=(4, 4), unit="rad"),
    Spec("k_p_n_m_per_rad", list, _POS, 1e4, length=(4, 4), unit="N m/rad"),
    Spec("k_y_n_m_per_rad", list, _POS, 1e4, length=(4, 4), unit="N m/rad"),
    Spec("rotor_mass_kg", float, _POS, 10.0, unit="kg"),
    Spec("body_mass_kg", float, _POS, 10.0, unit="kg"),
    Spec("beam_linear_density_kg_per_m", float, _POS, 100.0, unit="kg/m"),
    Spec("beam_width_m", float, _POS, 0.5, unit="m"),
    Spec("beam_thickness_m", float, _POS, 0.1, unit="m"),
    Spec("foot_linear_density_kg_per_m", float, _POS, 100.0, unit="kg/m"),
    Spec("foot_bar_height_m", float, _POS, 0.2, unit="m"),
    Spec("joint_damping_n_m_s_per_rad", float, 0.0, 100.0, unit="N m s/rad"),
    Spec("rotor_offset_y_m", float, -0.5, 0.5, unit="m"),
    Spec("rotor_shaft_tilt_rad", float, -1.5708, 1.5708, unit="rad"),
    Spec("l_o_direction_rad", float, -6.2832, 6.2832, unit="rad"),
    Spec("motor_radius_m", float, _POS, 0.2, unit="m"),
    Spec("motor_length_m", float, _POS, 0.5, unit="m"),
    Spec("rotor_max_torque_n_m", float, _POS, 1e3, unit="N m"),
]
GROUND_SPECS = [
    Spec("k_x_n_per_m", float, 0.0, 1e9, unit="N/m"),
    Spec("k_y_n_per_m", float, 0.0, 1e9, unit="N/m"),
    Spec("k_z_n_per_m", float, _POS, 1e9, unit="N/m"),
    Spec("d_x_n_s_per_m", float, 0.0, 1e6, unit="N s/m"),
    Spec("d_y_n_s_per_m", float, 0.0, 1e6, unit="N s/m"),
    Spec("d_z_n_s_per_m", float, 0.0, 1e6, unit="N s/m"),
]


@dataclass(frozen=True)
class GroundParams:
    """Table 2: spring and damper coefficients of Eqs. 2-7, per contact point."""

    k_x_n_per_m: float
    k_y_n_per_m: float
    k_z_n_per_m: float
    d_x_n_s_per_m: float
    d_y_n_s_per_m: float
    d_z_n_s_per_m: float


@dataclass(frozen=True)
class RobotParams:
    l_o_m: float
    l_r_m: float
    l_b1_m: float
    l_b2_m: float
    l_b3_m: float
    l_y_m: tuple[float, ...]
    alpha_p_rad: tuple[float, ...]
    k_p_n_m_per_rad: tuple[float, ...]
    k_y_n_m_per_rad: tuple[float, ...]
    rotor_mass_kg: float
    body_mass_kg: float
    beam_linear_density_kg_per_m: float
    beam_width_m: float
    beam_thickness_m: float
    foot_linear_density_kg_per_m: float
    foot_bar_height_m: float
    joint_damping_n_m_s_per_rad: float
    rotor_offset_y_m: float
    rotor_shaft_tilt_rad: float
    l_o_direction_rad: float
    motor_radius_m: float
    motor_length_m: float
    rotor_max_torque_n_m: float
    ground: GroundParams

    @property
    def beam_mass_kg(self) -> float:
        return self.beam_linear_density_kg_per_m * sum(self.l_y_m)

    @property
    def foot_length_m(self) -> float:
        """The foot's length (m): two side bars and the cross bar."""
        return 2 * self.l_b1_m + self.l_b2_m

    @property
    def foot_mass_kg(self) -> float:
        return self.foot_linear_density_kg_per_m * self.foot_length_m

    @property
    def motor_mass_kg(self) -> float:
        """Table 1's M less the foot and the beam (see config/robot.yaml)."""
        return self.body_mass_kg - self.beam_mass_kg - self.foot_mass_kg

    def with_motor_mass(self, motor_kg: float) -> RobotParams:
        """A copy whose motor weighs ``motor_kg`` (kg), Table 1's M and the beam kept: the
        foot's density takes what the motor gives up or gains (ParameterError where no
        mass is left for it)."""
        foot = (self.body_mass_kg - self.beam_mass_kg - motor_kg) / self.foot_length_m
        return self.replace(foot_linear_density_kg_per_m=foot)

    def replace(self, **changes) -> RobotParams:
        """A copy with some values changed, validated again (used by calibration)."""
        d = self.to_dict()
        g = dict(d.pop("ground"))
        for k, v in changes.items():
            if k in g:
                g[k] = v
            else:
                d[k] = v
        return robot_params_from_dict({**d, "ground": g})

    def to_dict(self) -> dict:
        d = {f.name: getattr(self, f.name) for f in fields(self)}
        d["ground"] = {f.name: getattr(self.ground, f.name) for f in fields(GroundParams)}
        for k, v in d.items():
            if isinstance(v, tuple):
                d[k] = list(v)
        return d


def robot_params_from_dict(raw: dict, where: str = "robot") -> RobotParams:
    raw = dict(raw)
    if "ground" not in raw or not isinstance(raw["ground"], dict):
        raise ParameterError(f"{where}: parameter 'ground' is missing: must be a mapping")
    ground = GroundParams(**validate(raw.pop("ground"), GROUND_SPECS, f"{where}.ground"))
    vals = validate(raw, ROBOT_SPECS, where)
    vals = {k: tuple(v) if isinstance(v, list) else v for k, v in vals.items()}
    params = RobotParams(ground=ground, **vals)
    if params.motor_mass_kg <= 0.01:
        raise ParameterError(
            f"{where}: parameter 'body_mass_kg' = {params.body_mass_kg:g}: must exceed the beam "
            f"({params.beam_mass_kg:.3f} kg) and foot ({params.foot_mass_kg:.3f} kg) masses "
            "by at least 0.01 kg (the motor's share)"
        )
    return params


def load_robot_params(path: str | Path | None = None) -> RobotParams:
    path = Path(path) if path else DEFAULT_ROBOT_YAML
    try:
        with open(path) as f:
            raw = yaml.safe_load(f)
    except OSError as e:
        raise ParameterError(f"model file '{path}' cannot be read: {e.strerror}") from None
    except (yaml.YAMLError, UnicodeDecodeError):
        raise ParameterError(f"model file '{path}' is not valid YAML") from None
    if not isinstance(raw, dict):
        raise ParameterError(f"model file '{path}' is not a YAML mapping")
    return robot_params_from_dict(raw, where=str(path.name))
