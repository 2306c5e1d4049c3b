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
writes ``steering.csv``: one row per body, omega and start angle.
"""

from __future__ import annotations

import csv
import itertools
import math
import sys
from pathlib import Path

import numpy as np

from hopper_sim.analysis.motion import heading_rate_fit
from hopper_sim.body.robot_params import RobotParams, load_robot_params
from hopper_sim.common.cli import OneLineParser, float_in, grid_entry, int_in
from hopper_sim.common.contract import ExitCode
from hopper_sim.common.param_spec import ParameterError
from hopper_sim.launch.workers import interruptible, worker_pool
from hopper_sim.nodes.sim_params import SIM_SPECS
from hopper_sim.science.calibration.body import body
from hopper_sim.science.calibration.statements import attractors_rad_s
from hopper_sim.science.characterize import run_constant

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
    tasks = [(label, p, w, a, duration_s) for label, p in bodies(base, grid)
             for w in attractors_rad_s() for a in START_ANGLES_RAD]  # fmt: skip
    with worker_pool(jobs) as ex:
        return list(ex.map(_one, tasks))


def write_csv(rows: list[dict], path: Path) -> None:
    """The runs as ``steering.csv`` (``COLUMNS``), its directory made where missing."""
    path.parent.mkdir(parents=True, exist_ok=True)
    with open(path, "w", newline="") as f:
        w = csv.DictWriter(f, COLUMNS)
        w.writeheader()
        w.writerows(rows)


PROG = "python -m hopper_sim.science.steering"  # no console script of its own


@interruptible(PROG)
def main(argv=None) -> int:
    ap = OneLineParser(prog=PROG, description=__doc__)
    ap.add_argument("--out", type=Path, required=True)
    longest = next(s for s in SIM_SPECS if s.name == "duration_s").hi
    ap.add_argument(
        "--duration",
        type=float_in(2 * FIT_FROM_S, longest, "s"),
        default=60.0,
        help="sim s per run",
    )
    ap.add_argument("--grid", type=grid_entry, action="append", default=[], metavar="NAME=V1,V2")
    ap.add_argument("--model", help="robot YAML (default config/robot.yaml)")
    ap.add_argument("--jobs", type=int_in(1), default=2)
    args = ap.parse_args(argv)
    try:
        base = load_robot_params(args.model)
        grid = dict(args.grid)
        bodies(base, grid)  # every grid value checked before anything runs
    except (ParameterError, ValueError, TypeError) as e:
        print(f"{PROG}: {e}", file=sys.stderr)
        return ExitCode.USAGE
    rows = run(base, grid, args.duration, args.jobs)
    write_csv(rows, args.out / "steering.csv")
    print(f"wrote {args.out / 'steering.csv'} ({len(rows)} runs)")
    return ExitCode.OK


if __name__ == "__main__":
    raise SystemExit(main())
