"""``hopper-guidance``: is the goal approach guided? The distance feedback against its
own absence, with the goal at bearings all around the start (docs/guidance.md).

``hopper-guidance run --out DIR [--params FILE] [--sigmas 50,100,150,200] [--trials tuning]``
    Both arms (``trials.Arm``) of the setting a ``hopper-demo --params`` file gives (the
    defaults without one) on the core loop, every trial kept as it ends in
    ``DIR/trials.jsonl`` (run again to resume), then the report below.
``hopper-guidance report DIR [--params FILE] [--sigmas ...] [--trials tuning]``
    From the stored trials: ``DIR/guidance.csv`` (a row per sigma and goal, and over all
    goals: both arms' average and minimum distance, the share within 0.3 and 0.5 m at some
    time and when, the feedback's advantage with its standard error over seeds),
    ``DIR/polar.png`` (the average distance per goal bearing, both arms) and
    ``DIR/fig9_guidance.png`` (Fig. 9 over the bearings, both arms).
``hopper-guidance check --out DIR [--params FILE] [--sigmas ...] [--jobs 2]``
    The held-out check (the config's ``check`` trials, fixed before any run; with
    ``--trials first_check``, the check those trials made, run again) through the
    node graph, each trial a composed graph recording a bag (in ``--runs``, default
    ``./bags/guidance_check_<setting>``), each bag scored (``graph``) into DIR; then the
    report, in DIR. Resumable as a campaign is.
``hopper-guidance plane --out DIR [--params FILE] [--k 0.5,1,2] [--sigmas ...] [--seeds 4]``
    Both arms over the k x sigma plane (Sec. 5: "the constant in A(t) and the noise level
    can be further optimized"), on the first SEEDS tuning trials: ``DIR/plane.csv`` and
    ``DIR/plane.png``, the feedback's advantage (over all goals) at each point.
``hopper-guidance gaits [--params FILE] --omegas 26.5:28.5:0.5 [--duration 40]``
    Each omega held alone on the setting's body: the heading rate (deg/s) and speed
    (mm/s) fitted from 10 s (``goal.trial.gait_line``), and the ASM's own spread of
    omega in the first well at each config sigma (at the start distance): whether the
    noise within a well can turn the heading both ways.
``hopper-guidance screen --out DIR [--bodies 64]``
    The body statements (Fig. 8a's wander, the fast gait's straightness: ``statements``)
    of the first N bodies of the box's Sobol sequence (``config/guidance.yaml`` ``box``),
    into ``DIR/screen.csv``.
``hopper-guidance map --out DIR [--bodies 64] [--top 8] [--sigmas 150] [--seeds 4]``
    Both arms on the TOP screened bodies nearest to passing (passing first), on the first
    SEEDS tuning trials: ``DIR/map.csv``, the feedback's advantage over the box.
``hopper-guidance wander --out DIR --search SEARCH [--top 10] [--noise-gains 1.3,1.7,3,5]``
    Fig. 8a's wander of the TOP bodies a search passed (its ``screen.csv`` order: the
    lowest cost first) at each noise gain, past the edges of Fig. 8's band 1.3-1.7:
    ``DIR/wander.csv``, and per gain how many bodies hold it.
``hopper-guidance search --out DIR [--generations 10] [--top 6] [--sigmas 150] [--seeds 4]``
    Stage 1, CMA-ES over the box on Sec. 3.2's statements (the goal search's gate) and
    the fast gait's straightness (``search``, seconds a body: ``DIR/screen.csv``); stage 2,
    both arms on the TOP passing bodies of lowest cost, on the first SEEDS tuning trials
    (``DIR/map.csv``). Run again, with more generations, to resume or extend.
"""

from __future__ import annotations

from pathlib import Path

from hopper_sim.common.cli import (
    OneLineParser,
    float_in,
    input_errors_in_one_line,
    int_in,
    number_grid,
)
from hopper_sim.common.param_spec import ParameterError
from hopper_sim.launch.workers import interruptible
from hopper_sim.science.guidance.box_cli import cmd_map, cmd_screen, cmd_search, cmd_wander
from hopper_sim.science.guidance.cli_setting import progress as _progress
from hopper_sim.science.guidance.cli_setting import setting as _setting

PROG = "hopper-guidance"
TRIAL_SETS = ("tuning", "check", "first_check")  # config/guidance.yaml ``trials``


def cmd_run(args) -> int:
    cfg, sigmas, trials, (label, body, goal, asm) = _setting(args)  # checked, then physics
    from hopper_sim.science.goal.store import TrialStore, executor
    from hopper_sim.science.guidance.run import measure

    args.out.mkdir(parents=True, exist_ok=True)
    store = TrialStore(args.out / "trials.jsonl")
    with executor(args.jobs, args.dask_scheduler) as pool:
        measure(pool, store, label, body, goal, asm, cfg, sigmas, trials, _progress(what="trials"))
    return cmd_report(args)


def cmd_check(args) -> int:
    import yaml

    # the held-out trials: a new check's, or first_check's to run that used check again
    # (the same trials, the same figures): never the tuning trials through the graph
    args.trials = "first_check" if args.trials == "first_check" else "check"
    cfg, sigmas, trials, (label, _body, goal, asm) = _setting(args)
    p = (yaml.safe_load(args.params.read_text()) if args.params else None) or {}
    model = (p.get("sim") or {}).get("model_file")
    from hopper_sim.science.guidance.graph import run_check

    done = [0]

    def on_done(_outcome):
        done[0] += 1
        print(f"  {done[0]} graph trials done", flush=True)

    sim = {"model_file": str(Path(model).resolve())} if model else {}
    runs = args.runs or Path("bags") / f"guidance_check_{label}"
    print(f"the check's runs and bags: {runs}", flush=True)
    run_check(args.out, runs, label, cfg, goal, asm, sim, sigmas, trials, args.jobs, on_done)
    return cmd_report(args)


def cmd_report(args) -> int:
    path = args.out / "trials.jsonl"
    if not path.is_file():
        raise ParameterError(f"{path}: no stored trials (run hopper-guidance run first)")
    cfg, sigmas, trials, (label, _body, goal, _asm) = _setting(args)
    from hopper_sim.analysis.guidance_figures import plot_fig9, plot_polar
    from hopper_sim.common.cells import write_rows
    from hopper_sim.common.seeds import trial_seed
    from hopper_sim.science.goal.store import TrialStore
    from hopper_sim.science.guidance.score import fig8b_line, lines, table
    from hopper_sim.science.guidance.trials import bearing_goals

    rows = TrialStore(path).rows
    tab = [
        r for s in sigmas for r in table(rows, label, cfg, [s], [trial_seed(s, t) for t in trials])
    ]
    if not tab:
        raise ParameterError(f"{path}: no finished seed of setting {label} on these trials")
    goals = bearing_goals(goal, int(cfg["bearings"]))
    write_rows(args.out / "guidance.csv", [{"setting": label, **r} for r in tab])
    plot_polar(args.out / "polar.png", tab, goals)
    plot_fig9(args.out / "fig9_guidance.png", tab)
    print("\n".join(lines(tab, goals, cfg["near_m"])))
    line = fig8b_line(rows, label, cfg, sigmas, trials)
    if line:
        print(line)
    print(f"wrote {args.out}")
    return 0


VERBS = {
    "run": "run both arms on the core loop, then report",
    "report": "report the stored trials",
    "check": "the held-out check through the node graph, then report",
    "plane": "both arms over the k x sigma plane",
    "gaits": "heading rate and speed at each omega; omega's spread in the first well",
    "screen": "the body statements over the box",
    "map": "the screen, then both arms on the bodies nearest to passing",
    "search": "CMA-ES on the body statements, then both arms on the best that pass",
    "wander": "Fig. 8a's wander of a search's best bodies at noise gains past the band",
}


def _common(p) -> None:
    """The options every verb takes: the setting, the config, the sigmas, the trials."""
    p.add_argument("--params", type=Path, default=None,
                   help="a hopper-demo --params file (default: the YAMLs' setting)")  # fmt: skip
    p.add_argument("--config", type=Path, default=None,
                   help="the measurement's YAML (default: config/guidance.yaml)")  # fmt: skip
    p.add_argument("--sigmas", type=number_grid(0.0, 1e4), default=None,
                   help="noise levels (default: the config's, Sec. 4.2's four)")  # fmt: skip
    p.add_argument("--trials", choices=TRIAL_SETS, default="tuning",
                   help="the config's trial numbers: tuning, or the held-out check "
                   "(default: tuning; check runs the check's, or first_check's)")  # fmt: skip


def cmd_plane(args) -> int:
    cfg, sigmas, trials, (label, body, goal, asm) = _setting(args)
    from hopper_sim.analysis.guidance_figures import plot_plane
    from hopper_sim.common.cells import write_rows
    from hopper_sim.science.goal.store import TrialStore, executor
    from hopper_sim.science.guidance.sweeps import advantage_line, all_goals_rows, measure_many

    trials = trials[: args.seeds]
    args.out.mkdir(parents=True, exist_ok=True)
    store = TrialStore(args.out / "trials.jsonl")
    settings = {f"{label}_k{k:g}": (body, {**asm, "k": k}) for k in args.k}
    with executor(args.jobs, args.dask_scheduler) as pool:
        measure_many(pool, store, settings, goal, cfg, sigmas, trials, _progress())
    out = []
    for k, name in zip(args.k, settings, strict=True):
        for r in all_goals_rows(store.rows, name, cfg, sigmas, trials):
            out.append({"setting": label, "k": k, **r})
            print(advantage_line(f"k {k:g}", r))
    write_rows(args.out / "plane.csv", out)
    plot_plane(args.out / "plane.png", out)
    print(f"wrote {args.out}")
    return 0


def cmd_gaits(args) -> int:
    _cfg, sigmas, _t, (_label, body, _goal, asm) = _setting(args)
    from hopper_asm.asm_params import asm_config
    from hopper_sim.science.goal.trial import constant_run, gait_line
    from hopper_sim.science.guidance.sweeps import first_well_spread

    for s in sigmas:
        mean, sd = first_well_spread(asm_config(**{**asm, "sigma": float(s)}), s)
        print(f"sigma {s:g}: omega in the first well {mean:.2f} +- {sd:.3f} rad/s "
              f"(sd over 250 s at the start distance)")  # fmt: skip
    for w in args.omegas:
        g = gait_line(constant_run(body, w, args.duration), 10.0)
        print(f"omega {w:g} rad/s: heading rate {g['rate_deg_s']:+.3f} deg/s, "
              f"speed {g['speed_mm_s']:.2f} mm/s, turn radius {g['radius_m']:.2f} m")  # fmt: skip
    return 0


def parse_args(argv):
    ap = OneLineParser(prog=PROG, description=__doc__.split("\n\n")[0])
    sub = ap.add_subparsers(dest="verb", required=True)
    for name, text in VERBS.items():
        p = sub.add_parser(name, help=text, description=text)
        if name == "report":
            p.add_argument("out", type=Path, help="the results' directory")
        elif name == "gaits":
            p.add_argument("--omegas", type=number_grid(0.0, 200.0), required=True,
                           help="rotor frequencies held, rad/s (A:B:STEP or A,B,...)")  # fmt: skip
            p.add_argument("--duration", type=float_in(11.0, 3600.0), default=40.0,
                           help="s of each run, fitted from 10 s (40)")  # fmt: skip
        else:
            p.add_argument("--out", type=Path, required=True, help="the results' directory")
            p.add_argument("--jobs", type=int_in(1, 64), default=2, help="worker processes (2)")
        if name == "check":
            p.add_argument("--runs", type=Path, default=None,
                           help="the trials' run directories and bags "
                           "(default: ./bags/guidance_check_<setting>)")  # fmt: skip
        if name == "search":
            p.add_argument("--generations", type=int_in(0, 1000), default=10,
                           help="CMA-ES generations in all, a resume included (10)")  # fmt: skip
        if name == "wander":
            p.add_argument("--search", type=Path, required=True,
                           help="a hopper-guidance search's directory")  # fmt: skip
            p.add_argument("--noise-gains", type=number_grid(0.0, 10.0),
                           default=[1.3, 1.7, 3.0, 5.0],
                           help="Eq. 12's noise gains (1.3,1.7,3,5; band 1.3-1.7)")  # fmt: skip
        if name in ("run", "screen", "map", "plane", "search", "wander"):
            p.add_argument("--dask-scheduler", metavar="ADDRESS",
                           help="run the tasks on a Dask cluster instead")  # fmt: skip
        if name in ("screen", "map"):
            p.add_argument("--bodies", type=int_in(1, 4096), default=64,
                           help="the first N points of the box's Sobol sequence (64)")  # fmt: skip
        if name in ("map", "search", "wander"):
            least = 0 if name == "search" else 1  # 0: the search's first stage alone
            p.add_argument("--top", type=int_in(least, 512), default=8,
                           help="bodies measured, the nearest to passing (8)")  # fmt: skip
        if name == "plane":
            p.add_argument("--k", type=number_grid(1e-6, 1e6), default=[0.5, 1.0, 2.0],
                           help="the values of k (Eq. 14) (0.5,1,2)")  # fmt: skip
        if name in ("map", "plane", "search"):
            p.add_argument("--seeds", type=int_in(1, 1000), default=4,
                           help="the first N trials of the chosen set (4)")  # fmt: skip
        _common(p)
    return ap.parse_args(argv)


COMMANDS = {"run": cmd_run, "report": cmd_report, "check": cmd_check, "plane": cmd_plane,
            "gaits": cmd_gaits, "screen": lambda a: cmd_screen(a) and 0, "map": cmd_map,
            "search": cmd_search, "wander": cmd_wander}  # fmt: skip


@interruptible(PROG)
def main(argv=None) -> int:
    args = parse_args(argv)
    return input_errors_in_one_line(PROG, lambda: COMMANDS[args.verb](args))


if __name__ == "__main__":
    raise SystemExit(main())
