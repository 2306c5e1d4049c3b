"""``hopper-noise-scale``: the scale of Eq. 12's noise (``noise_gain``) and Fig. 9 over sigma.

``hopper-noise-scale ladder --out DIR [--jobs J]``
    Fig. 8's four statements on the ASM core alone over the gains of
    ``config/noise_scale.yaml`` (``ladder``): ``DIR/ladder_band.csv`` (each gain's
    verdicts), ``DIR/ladder_map.csv`` and ``ladder_map.png`` (median switches over
    (sigma, gain)); prints the band where all four hold. Minutes on two cores.
``hopper-noise-scale curve --out DIR [--params FILE] [--sigmas 0:400:25] [--trials 10]``
    Fig. 9 as a curve for the reading of a ``hopper-demo --params`` file (body, goal,
    ASM values: ``curve``): ``DIR/curve_<label>.csv`` and ``.png``; prints where the
    minimum of the average and of the minimum distance falls, with its spread.
"""

from __future__ import annotations

from pathlib import Path

from hopper_sim.common.cells import write_rows
from hopper_sim.common.cli import (
    OneLineParser,
    input_errors_in_one_line,
    int_in,
    number_grid,
    positive_float,
)
from hopper_sim.common.paper import TRIAL_DURATION_S
from hopper_sim.launch.workers import interruptible


def cmd_ladder(args) -> int:
    from hopper_sim.science.noise import ladder as ld
    from hopper_sim.science.noise import ladder_run as lr

    cfg = ld.load_config(args.config)
    store = lr.run(args.out, cfg, args.jobs, args.dask_scheduler)
    verdicts = lr.verdicts(store, cfg)
    lr.write_band(args.out / "ladder_band.csv", verdicts)
    runs = ld.band({g: {k: v[k] for k in ld.STATEMENTS} for g, v in verdicts.items()})
    table = lr.map_table(store, cfg)
    write_rows(args.out / "ladder_map.csv", table)
    lr.plot_map(args.out / "ladder_map.png", table, runs, cfg)
    for k in ld.STATEMENTS:
        ok = [g for g, v in verdicts.items() if v[k]]
        print(f"{k}: holds for gains {ok[0]:g}-{ok[-1]:g}" if ok else f"{k}: holds for no gain")
    print("band: " + (", ".join(f"{lo:g}-{hi:g}" for lo, hi in runs) or "none"))
    return 0


def cmd_curve(args) -> int:
    from hopper_sim.science.noise import curve as cv

    label, rows, asm = cv.run(
        args.out, args.params, args.sigmas, args.trials, args.duration, args.jobs,
        args.dask_scheduler, args.reuse,
    )  # fmt: skip
    tab = cv.table(rows)
    gain = float(asm.get("noise_gain", cv.default_gain()))
    write_rows(args.out / f"curve_{label}.csv", tab)
    cv.plot(args.out / f"curve_{label}.png", tab, gain)
    for r in tab:
        print(
            f"sigma {r['sigma']:g}: average {r['avg_m']:.3f} +- {r['avg_se_m']:.3f} m, "
            f"minimum {r['min_m']:.3f} +- {r['min_se_m']:.3f} m, "
            f"switches median {r['switches_median']:g}"
        )
    for key, what in (("avg_m", "average"), ("min_m", "minimum")):
        at, spread = cv.optimum(tab, key)
        print(f"lowest {what} distance at sigma {at:g} (spread {spread:.0f})")
    print(f"wrote {args.out / f'curve_{label}.csv'} and .png")
    return 0


def parse_args(argv):
    ap = OneLineParser(prog="hopper-noise-scale", description=__doc__.split("\n\n")[0])
    sub = ap.add_subparsers(dest="verb", required=True)
    common = OneLineParser(add_help=False)
    common.add_argument("--out", type=Path, required=True, help="the results' directory")
    common.add_argument("--jobs", type=int_in(1, 64), default=2, help="worker processes (2)")
    common.add_argument(
        "--dask-scheduler", metavar="ADDRESS", help="run the tasks on a Dask cluster instead"
    )
    lad = sub.add_parser("ladder", parents=[common], help="Fig. 8's band of noise gains")
    lad.add_argument("--config", type=Path, default=None, help="config/noise_scale.yaml")
    cur = sub.add_parser("curve", parents=[common], help="Fig. 9 over a sigma grid")
    cur.add_argument("--params", type=Path, default=None, help="a hopper-demo --params file")
    cur.add_argument(
        "--sigmas", type=number_grid(0.0, 1e4), default=[25.0 * i for i in range(17)],
        help="sigma values or LO:HI:STEP (default 0:400:25)",
    )  # fmt: skip
    cur.add_argument("--trials", type=int_in(2, 1000), default=10, help="trials a sigma (10)")
    cur.add_argument("--duration", type=positive_float, default=TRIAL_DURATION_S,
                     help="s (Sec. 4.1)")  # fmt: skip
    cur.add_argument(
        "--reuse", type=Path, default=None, metavar="SUMMARY_CSV",
        help="a noise sweep's summary.csv of the same --params: its trials count as done",
    )  # fmt: skip
    return ap.parse_args(argv)


@interruptible("hopper-noise-scale")
def main(argv=None) -> int:
    args = parse_args(argv)
    return input_errors_in_one_line(
        "hopper-noise-scale", lambda: {"ladder": cmd_ladder, "curve": cmd_curve}[args.verb](args)
    )


if __name__ == "__main__":
    raise SystemExit(main())
