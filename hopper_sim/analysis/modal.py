"""``hopper-modal [--model robot.yaml]``: the eight modes of the linearised body, foot
welded (``analysis.modal_model``; docs/calibration.md for what they show), after the
check of its Jacobians (``analysis.modal_check``), as a table at two rotor angles."""

from __future__ import annotations

import math
import sys

import numpy as np

from hopper_sim.analysis import modal_check, modal_model
from hopper_sim.analysis.modal_model import JOINT_NAMES, Analysis
from hopper_sim.body.robot_params import load_robot_params
from hopper_sim.common.cli import OneLineParser, input_errors_in_one_line
from hopper_sim.common.contract import ExitCode
from hopper_sim.common.param_spec import ParameterError


def table(a: Analysis) -> str:
    hdr = (
        f"rotor angle {a.rotor_angle:.4f} rad | motor {a.params.motor_mass_kg * 1e3:.1f} g | "
        f"eq. residual {a.residual:.1e} N m | K asym {a.K_asym:.1e} N m/rad | "
        f"clearance {a.min_clearance_m * 1e3:.1f} mm\n"
        f"q0 (rad): "
        + " ".join(f"{n}={q:+.4f}" for n, q in zip(JOINT_NAMES, a.q0, strict=True))
        + "\n"
    )
    lines = [
        (
            "| # | w (rad/s) | f (Hz) | zeta modal | zeta exact "
            "| joint shape P1 Y1 P2 Y2 P3 Y3 P4 Y4 | motor-COM dir (x,y,z) "
            "| vert frac motor | vert frac beam tip | norm d motor (m/rad) |"
        ),
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for i, m in enumerate(a.modes):
        dbt = a.J_btip @ m.joint_shape
        dm = a.J_motor @ m.joint_shape
        lines.append(
            f"| {i + 1} | {m.omega_rad_s:.2f} | {m.omega_rad_s / (2 * math.pi):.2f} | "
            f"{m.damping_ratio:.4f} | {a.zeta_exact[i]:.4f} | "
            + " ".join(f"{s:+.2f}" for s in m.joint_shape)
            + " | ("
            + ", ".join(f"{c:+.2f}" for c in m.tip_direction_xyz)
            + f") | {m.vertical_fraction:.3f} | {dbt[2] ** 2 / (dbt @ dbt):.3f}"
            + f" | {np.linalg.norm(dm):.3f} |"
        )
    return hdr + "\n".join(lines)


def main(argv=None) -> int:
    ap = OneLineParser(
        prog="hopper-modal", description="Modes of the linearised body, foot welded."
    )
    ap.add_argument("--model", default=None, help="robot YAML (default config/robot.yaml)")
    args = ap.parse_args(argv)
    return input_errors_in_one_line("hopper-modal", lambda: run(args.model), (ParameterError,))


def run(model: str | None) -> int:
    """The Jacobian check and the modes' tables of the body ``model`` describes."""
    p = load_robot_params(model)
    print(
        "Jacobian check (max |pybullet - finite difference|, m/rad):",
        {k: f"{v:.1e}" for k, v in modal_check.check_jacobian(p).items()},
    )
    for ra in (0.0, math.pi / 2):
        print(f"\n### rotor angle {ra:.4f} rad")
        print(table(modal_model.analyse(p, ra)))
    return ExitCode.OK


if __name__ == "__main__":
    sys.exit(main())
