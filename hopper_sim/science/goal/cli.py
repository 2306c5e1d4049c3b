"""Identify the body on the paper's outcome: CMA-ES over the values the paper leaves open,
Fig. 9's shape on tuning seeds as the objective, Sec. 3.2's statements as constraints
(``config/goal_search.yaml``: ranges, seeds, gate, weights). Physics core and ASM core in
one loop (``trial.asm_trial``: the graph's trajectories bit for bit).

``hopper-goal-search search --out DIR [--generations N] [--jobs J] [--resume]``
    Each candidate: the statements' three probe runs and the screen's proxies (seconds),
    then, under the gate, the reduced sweep (the sigmas x the tuning seeds x 250 s) scored
    by ``analysis.goal_score`` (``search``, ``evaluate``).
``hopper-goal-search screen --out DIR --from CSV [--limit N] [--jobs J]``
    The proxies of bodies already evaluated elsewhere (a calibration's evaluations.csv).
``hopper-goal-search score --out DIR --candidate ID [--held-out] [--jobs J]``
    One candidate of DIR (or the start) swept on the tuning or the held-out seeds.
``hopper-goal-search export --out DIR --candidate ID``
    The candidate's model file and the ``hopper-demo --params`` file that runs it.
``hopper-goal-search map --out DIR [--points N] [--steps K]``
    Where in the box sigma 150 beats sigma 50 (``map``): a Sobol sample of the
    volume and a slice over its two most influential unknowns.
"""

from __future__ import annotations

import math
from pathlib import Path

from hopper_asm.asm import NoiseModel
from hopper_sim.body.robot_params import load_robot_params
from hopper_sim.common.cli import OneLineParser, float_in, input_errors_in_one_line
from hopper_sim.launch.workers import interruptible
from hopper_sim.science.goal.candidates import NOISE_GAIN, SCALES, WHITE, export, load_config
from hopper_sim.science.goal.evaluate import score_candidate, screen, shape
from hopper_sim.science.goal.map import run_map
from hopper_sim.science.goal.search import search

PROG = "hopper-goal-search"


def _common() -> OneLineParser:
    common = OneLineParser(add_help=False)
    common.add_argument("--out", type=Path, required=True, help="the search's directory")
    common.add_argument(
        "--config", type=Path, default=None, help="search YAML (config/goal_search.yaml)"
    )
    common.add_argument("--model", default=None, help="base robot YAML (config/robot.yaml)")
    common.add_argument("--jobs", type=int, default=2, help="worker processes (default 2)")
    common.add_argument(
        "--dask-scheduler", metavar="ADDRESS", help="run the tasks on a Dask cluster instead"
    )
    return common


def _verbs(ap: OneLineParser) -> None:
    sub, common = ap.add_subparsers(dest="verb", required=True), _common()
    s = sub.add_parser("search", parents=[common], help="CMA-ES on the tuning seeds")
    s.add_argument(
        "--generations", type=int, default=10, help="generations in all (resumed ones count)"
    )
    s.add_argument("--seed", type=int, default=1, help="optimiser seed")
    s.add_argument("--resume", action="store_true", help="go on from OUT/state.pkl")
    c = sub.add_parser("score", parents=[common], help="sweep one candidate")
    c.add_argument("--candidate", default="best", help="start | best | a candidate id of OUT")
    c.add_argument("--held-out", action="store_true", help="on the held-out seeds (the check)")
    c.add_argument("--motor-scale", type=float, default=1.0, help="motor mass x this (M kept)")
    c.add_argument("--damping-scale", type=float, default=1.0, help="joint damping x this")
    c.add_argument(
        "--noise-model",
        choices=[m.value for m in NoiseModel],
        default=NoiseModel.HELD.value,
        help="Eq. 12's noise reading (asm_node.yaml noise_model; default held)",
    )
    h = sub.add_parser("shape", help="the goal score of a noise sweep's summary.csv")
    h.add_argument("summary", type=Path, help="summary.csv of hopper-demo --experiment noise-sweep")
    r = sub.add_parser("screen", parents=[common], help="proxies of bodies listed in a CSV")
    r.add_argument(
        "--from", dest="source", type=Path, required=True, help="CSV with the searched names"
    )
    r.add_argument("--limit", type=int, default=None, help="the first N rows only")
    e = sub.add_parser("export", parents=[common], help="a candidate's robot.yaml and --params")
    e.add_argument("--candidate", default="best", help="start | best | a candidate id of OUT")
    for p in (c, e):
        p.add_argument(
            "--noise-gain",
            type=float_in(0.0, 10.0),
            default=None,
            help="Eq. 12's noise scale (asm_node.yaml noise_gain; config/noise_scale.yaml)",
        )
    m = sub.add_parser("map", parents=[common], help="where sigma 150 beats 50 (the map)")
    m.add_argument("--points", type=int, default=32, help="Sobol bodies over the box (32)")
    m.add_argument("--steps", type=int, default=5, help="the slice's grid per axis (5)")
    m.add_argument("--seed", type=int, default=1, help="the Sobol scramble's seed (1)")
    m.add_argument("--centre", default="best", help="the slice's other values: start | best | ID")


def parse_args(argv):
    ap = OneLineParser(prog=PROG, description=__doc__.split("\n\n")[0])
    _verbs(ap)
    args = ap.parse_args(argv)
    scales = [getattr(args, k, 1.0) for k in SCALES]
    if not all(math.isfinite(v) and 0.5 <= v <= 2.0 for v in scales):
        ap.error("--motor-scale and --damping-scale must be in [0.5, 2]")
    if getattr(args, "jobs", 1) < 1 or getattr(args, "generations", 0) < 0:
        ap.error("--jobs must be >= 1 and --generations >= 0")
    if getattr(args, "points", 2) < 2 or getattr(args, "steps", 2) < 2:
        ap.error("--points and --steps must be >= 2")
    return args


def checks(args) -> dict:
    """A check's readings as searched values: the scales other than 1, white noise, a
    noise gain."""
    x = {k: v for k in SCALES if (v := getattr(args, k, 1.0)) != 1.0}
    if getattr(args, "noise_model", None) == NoiseModel.WHITE.value:
        x[WHITE] = 1.0
    return x | ({NOISE_GAIN: args.noise_gain} if args.noise_gain is not None else {})


def run(args, cfg: dict, base) -> None:
    """The verb of ``args`` on the config ``cfg`` and the robot ``base``."""
    pool = (args.jobs, args.dask_scheduler)
    if args.verb == "search":
        search(args.out, cfg, base, args.seed, args.generations, args.resume, *pool)
    elif args.verb == "score":
        score_candidate(args.out, cfg, base, args.candidate, checks(args), args.held_out, *pool)
    elif args.verb == "screen":
        screen(args.out, cfg, base, args.source, args.limit, *pool)
    elif args.verb == "export":
        export(args.out, cfg, base, args.candidate, checks(args))
    else:
        run_map(args.out, cfg, base, args.points, args.steps, args.seed, args.centre, *pool)


@interruptible(PROG)
def main(argv=None) -> int:
    args = parse_args(argv)

    def verb() -> int:
        if args.verb == "shape":
            print("\n".join(shape(args.summary, load_config(None))))
        else:
            run(args, load_config(args.config), load_robot_params(args.model))
        return 0

    return input_errors_in_one_line(PROG, verb)


if __name__ == "__main__":
    raise SystemExit(main())
