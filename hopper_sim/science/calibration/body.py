"""The body of a candidate: robot.yaml's with a reading's fixed values and the searched
ones, and the perturbed copies its robustness is judged on."""

from __future__ import annotations

import math

from hopper_sim.body.robot_params import RobotParams


def body(base: RobotParams, fixed: dict, x: dict[str, float]) -> RobotParams:
    """The robot of one candidate: ``base`` with the reading's ``fixed`` values and the
    searched ``x`` (robot.yaml names, their units); the motor mass (kg) is turned into the
    foot's density, M kept (``RobotParams.with_motor_mass``)."""
    vals = {**fixed, **x}
    motor = vals.pop("motor_mass_kg", None)
    if vals.get("l_o_direction_rad") == "continue":
        vals["l_o_direction_rad"] = sum(math.pi - a for a in base.alpha_p_rad)
    p = base.replace(**vals)
    if motor == "M":  # Table 1's M is the motor alone: the body weighs M + beam + foot
        return p.replace(body_mass_kg=base.body_mass_kg + p.beam_mass_kg + p.foot_mass_kg)
    return p if motor is None else p.with_motor_mass(motor)


def variant(p: RobotParams, spec: dict) -> tuple[RobotParams, float]:
    """A perturbed copy of ``p`` (``spec``: ``motor_scale``, the motor mass x this, moved
    to or from the foot, M kept; ``damping_scale``, the joint damping x this) and the
    rotor's start angle (rad, ``rotor_start_angle_rad``, default 0)."""
    if "motor_scale" in spec:
        p = p.with_motor_mass(p.motor_mass_kg * spec["motor_scale"])
    if "damping_scale" in spec:
        p = p.replace(
            joint_damping_n_m_s_per_rad=p.joint_damping_n_m_s_per_rad * spec["damping_scale"]
        )
    return p, float(spec.get("rotor_start_angle_rad", 0.0))
