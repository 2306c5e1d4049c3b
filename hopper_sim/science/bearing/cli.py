"""``hopper-bearing``: the bearing activity (Sec. 5's future work) set up and measured.

``hopper-bearing gaits [--params FILE] [--duration 60]``
    Each attractor's gait held alone on the body of a ``hopper-demo --params`` file (the
    default body without one): its direction of travel in the body frame, how persistent
    it is and its speed (``gaits``), and the ``bearing_heading_offset_rad`` line they give.
``hopper-bearing compare --out DIR --curve LABEL=CSV ... --campaign LABEL=SUMMARY ...``
    ``[--sigmas LO,HI]``: only those sigmas.
    Fig. 9's curves (``hopper-noise-scale curve`` tables) in one figure
    (``DIR/fig9_activities.png``), and per campaign and sigma the share of trials ending
    within ``common.paper.NEAR_M`` (0.3 m) of the goal and the mean time to the closest approach
    (``DIR/comparison.csv``, ``compare``).
``hopper-bearing tune --out DIR [--config FILE] [--jobs 2]``
    ``bearing_a_min`` and k on tuning seeds of their own (``config/bearing_tune.yaml``,
    ``tune``): ``DIR/tune.csv`` (a row per setting and sigma) and ``DIR/tune.png`` (its
    curves), the choice by the config's rule and ``DIR/chosen_params.yaml``, the
    ``--params`` file of its held-out check.
"""

from __future__ import annotations

import math
from pathlib import Path

from hopper_sim.common.cells import write_rows
from hopper_sim.common.cli import (
    OneLineParser,
    input_errors_in_one_line,
    int_in,
    number_grid,
    positive_float,
)
from hopper_sim.common.paper import NEAR_M, PAPER_SIGMAS, TRIAL_DURATION_S
from hopper_sim.common.param_spec import ParameterError
from hopper_sim.launch.workers import interruptible

PROG = "hopper-bearing"
TUNE_TITLE = "The bearing activity's settings on tuning seeds (config/bearing_tune.yaml)"


def cmd_gaits(args) -> int:
    from hopper_asm.asm_params import asm_params
    from hopper_sim.science.bearing.gaits import gait_direction
    from hopper_sim.science.noise.curve import reading

    _label, body, _goal, asm = reading(args.params)
    attractors = asm_params(**asm)["attractors_rad_s"]
    gaits = [gait_direction(body, w, args.duration) for w in attractors]
    for g in gaits:
        print(
            f"omega {g.omega_rad_s:g} rad/s: travels {math.degrees(g.direction_rad):.1f} deg "
            f"from the body's +x (resultant {g.resultant:.2f}), {g.speed_mm_s:.1f} mm/s"
        )
    offsets = ", ".join(f"{g.direction_rad:.3f}" for g in gaits)
    print(f"bearing_heading_offset_rad: [{offsets}]")
    return 0


def _pairs(items: list[str], what: str) -> dict[str, Path]:
    out = {}
    for item in items:
        label, sep, path = item.partition("=")
        if not (sep and label and path):
            raise ParameterError(f"--{what} {item!r}: must be LABEL=PATH")
        if not Path(path).is_file():
            raise ParameterError(f"--{what} {item!r}: {path} is not a file")
        out[label] = Path(path)
    return out


def cmd_compare(args) -> int:
    from hopper_sim.science.bearing import compare as cp
    from hopper_sim.science.noise.curve import default_gain

    def rows(path: Path) -> list[dict]:
        out = [r for r in cp.read_rows(path) if "sigma" in r]
        if args.sigmas is not None:
            lo, hi = min(args.sigmas), max(args.sigmas)
            out = [r for r in out if lo <= float(r["sigma"]) <= hi]
        if not out:
            raise ParameterError(f"{path}: no rows with a sigma (in the range asked)")
        return out

    curves = {k: rows(p) for k, p in _pairs(args.curve, "curve").items()}
    campaigns = {k: rows(p) for k, p in _pairs(args.campaign, "campaign").items()}
    tab = [r for label, rows in campaigns.items() for r in cp.campaign_table(label, rows)]
    args.out.mkdir(parents=True, exist_ok=True)
    if tab:
        write_rows(args.out / "comparison.csv", tab)
    if curves:
        cp.plot_curves(args.out / "fig9_activities.png", curves, args.gain or default_gain())
    for r in tab:
        print(
            f"{r['activity']} sigma {r['sigma']:g}: {r['ends_near_share']:.0%} end within "
            f"{NEAR_M:g} m ({r['comes_near_share']:.0%} come within), closest approach "
            f"at {r['closest_time_s']:.0f} +- {r['closest_time_se_s']:.0f} s, average "
            f"{r['avg_m']:.3f} m, minimum {r['min_m']:.3f} m"
        )
    print(f"wrote {args.out}")
    return 0


def cmd_tune(args) -> int:
    import yaml

    from hopper_sim.science.bearing import tune as tn
    from hopper_sim.science.bearing.compare import plot_curves
    from hopper_sim.science.noise.curve import default_gain

    cfg = tn.load_config(args.config)
    tab = tn.table(cfg, tn.run(args.out, cfg, args.jobs, args.dask_scheduler))
    write_rows(args.out / "tune.csv", tab)
    plot_curves(args.out / "tune.png", tn.curves(tab), default_gain(), TUNE_TITLE)
    for r in tab:
        print(
            f"a_min {r['bearing_a_min']:g}, k {r['k']:g}, sigma {r['sigma']:g}: average "
            f"{r['avg_m']:.3f} +- {r['avg_se_m']:.3f} m, minimum {r['min_m']:.3f} +- "
            f"{r['min_se_m']:.3f} m, switches median {r['switches_median']:g}"
        )
    best = tn.choose(tab)
    params = args.out / "chosen_params.yaml"
    params.write_text(yaml.safe_dump(tn.chosen_params(cfg, best), sort_keys=False))
    sigmas = ",".join(f"{s:g}" for s in PAPER_SIGMAS)
    print(
        f"chosen: a_min {best['bearing_a_min']:g}, k {best['k']:g} (sigma {best['sigma']:g}: "
        f"average {best['avg_m']:.3f} m); its held-out check: hopper-demo --experiment "
        f"noise-sweep --sigmas {sigmas} --trials 20 --duration {TRIAL_DURATION_S:g} "
        f"--params {params}"
    )
    return 0


def parse_args(argv):
    ap = OneLineParser(prog=PROG, description=__doc__.split("\n\n")[0])
    sub = ap.add_subparsers(dest="verb", required=True)
    g = sub.add_parser("gaits", help="each gait's direction of travel in the body frame")
    g.add_argument("--params", type=Path, default=None, help="a hopper-demo --params file")
    g.add_argument("--duration", type=positive_float, default=60.0, help="s of each gait (60)")
    c = sub.add_parser("compare", help="Fig. 9's curves and the campaigns side by side")
    c.add_argument("--out", type=Path, required=True, help="the results' directory")
    c.add_argument("--curve", action="append", default=[], metavar="LABEL=CSV",
                   help="a hopper-noise-scale curve table")  # fmt: skip
    c.add_argument("--campaign", action="append", default=[], metavar="LABEL=SUMMARY",
                   help="a noise sweep's summary.csv")  # fmt: skip
    c.add_argument("--sigmas", type=number_grid(0.0, 1e4), default=None, metavar="LO,HI",
                   help="only the sigmas from LO to HI (default: all the files hold)")  # fmt: skip
    c.add_argument("--gain", type=positive_float, default=None,
                   help="the curves' noise gain (asm_node.yaml's)")  # fmt: skip
    t = sub.add_parser("tune", help="bearing_a_min and k on tuning seeds")
    t.add_argument("--out", type=Path, required=True, help="the results' directory")
    t.add_argument("--config", type=Path, default=None, help="config/bearing_tune.yaml")
    t.add_argument("--jobs", type=int_in(1, 64), default=2, help="worker processes (2)")
    t.add_argument("--dask-scheduler", metavar="ADDRESS",
                   help="run the tasks on a Dask cluster instead")  # fmt: skip
    return ap.parse_args(argv)


@interruptible(PROG)
def main(argv=None) -> int:
    args = parse_args(argv)
    return input_errors_in_one_line(
        PROG,
        lambda: {"gaits": cmd_gaits, "compare": cmd_compare, "tune": cmd_tune}[args.verb](args),
    )


if __name__ == "__main__":
    raise SystemExit(main())
