"""The verbs over the box of bodies: ``screen``, ``map``, ``search`` and ``wander``
(``hopper-guidance``; the command line is ``cli``)."""

from __future__ import annotations

from hopper_sim.common.param_spec import ParameterError
from hopper_sim.science.guidance.cli_setting import progress as _progress
from hopper_sim.science.guidance.cli_setting import setting as _setting


def cmd_screen(args, log=print) -> list[dict]:
    cfg, _s, _t, (_label, base, _goal, asm) = _setting(args)
    from hopper_sim.common.cells import write_rows
    from hopper_sim.science.goal.store import TrialStore, executor
    from hopper_sim.science.guidance import screen as sc

    found = sc.bodies(base, sc.box_points(cfg, args.bodies))
    args.out.mkdir(parents=True, exist_ok=True)
    store = TrialStore(args.out / "screen.jsonl")
    with executor(args.jobs, args.dask_scheduler) as pool:
        rows = sc.screen(pool, store, found, cfg, asm, _progress())
    write_rows(args.out / "screen.csv", rows)
    n = len(rows)
    for key in ("slow_wander_holds", "fast_straight_holds"):
        log(f"{key[:-6]}: {sum(bool(r.get(key)) for r in rows)} of {n} bodies")
    log(f"both: {len(sc.passing(rows))} of {n} bodies; wrote {args.out / 'screen.csv'}")
    return rows


def cmd_map(args) -> int:
    rows = cmd_screen(args)
    cfg, sigmas, trials, (_label, body, goal, asm) = _setting(args)
    from hopper_sim.common.cells import write_rows
    from hopper_sim.science.goal.store import TrialStore, executor
    from hopper_sim.science.guidance import screen as sc
    from hopper_sim.science.guidance.sweeps import bodies_rows, measure_many

    trials = trials[: args.seeds]
    found = sc.bodies(body, sc.box_points(cfg, args.bodies))
    chosen = sc.closest(rows, cfg, args.top)
    store = TrialStore(args.out / "trials.jsonl")
    with executor(args.jobs, args.dask_scheduler) as pool:
        settings = {r["cid"]: (found[r["cid"]][1], asm) for r in chosen}
        measure_many(pool, store, settings, goal, cfg, sigmas, trials, _progress())
    out = bodies_rows(store.rows, chosen, lambda r: f"body {r['index']} ({r['cid']})",
                      cfg, sigmas, trials)  # fmt: skip
    write_rows(args.out / "map.csv", out)
    print(f"wrote {args.out / 'map.csv'}")
    return 0


def cmd_search(args) -> int:
    cfg, sigmas, trials, (_label, base, goal, asm) = _setting(args)
    from hopper_sim.common.cells import write_rows
    from hopper_sim.science.goal.store import TrialStore, executor
    from hopper_sim.science.guidance import search as se
    from hopper_sim.science.guidance.sweeps import bodies_rows, measure_many

    args.out.mkdir(parents=True, exist_ok=True)
    trials = trials[: args.seeds]
    with executor(args.jobs, args.dask_scheduler) as pool:
        s = se.BodySearch(cfg, base, asm, args.out)
        s.run(args.generations, pool)
        rows = s.rows()
        write_rows(args.out / "screen.csv", rows)
        picked = se.chosen(rows, args.top, s.box, float(cfg["search"]["apart"]))
        print(f"{sum(r['passes'] for r in rows)} of {len(rows)} bodies pass; measuring "
              f"{len(picked)}", flush=True)  # fmt: skip
        settings = {c: (p, asm) for c, (_x, p) in s.bodies_of(picked).items()}
        store = TrialStore(args.out / "trials.jsonl")
        measure_many(pool, store, settings, goal, cfg, sigmas, trials, _progress())
    out = bodies_rows(store.rows, picked, lambda r: f"body {r['cid']} (cost {r['cost']:.3f})",
                      cfg, sigmas, trials)  # fmt: skip
    if out:
        write_rows(args.out / "map.csv", out)
    print(f"wrote {args.out / 'screen.csv'}" + (f" and {args.out / 'map.csv'}" if out else ""))
    return 0


def cmd_wander(args) -> int:
    cfg, _s, _t, (_label, base, _goal, asm) = _setting(args)
    if not (args.search / "bodies.jsonl").is_file():
        raise ParameterError(f"{args.search}: no search here (hopper-guidance search first)")
    from hopper_sim.common.cells import write_rows
    from hopper_sim.science.goal.store import TrialStore, executor
    from hopper_sim.science.guidance import screen as sc
    from hopper_sim.science.guidance import search as se

    s = se.BodySearch(cfg, base, asm, args.search)
    picked = se.chosen(s.rows(), args.top, s.box, float(cfg["search"]["apart"]))
    if not picked:
        raise ParameterError(f"{args.search}: no body of the search passes")
    found = s.bodies_of(picked)
    args.out.mkdir(parents=True, exist_ok=True)
    store = TrialStore(args.out / "wander.jsonl")
    with executor(args.jobs, args.dask_scheduler) as pool:
        rows = sc.wander(pool, store, found, cfg, asm, args.noise_gains, _progress())
    write_rows(args.out / "wander.csv", rows)
    for g in args.noise_gains:
        at = [r for r in rows if r["noise_gain"] == g and not r.get("error")]
        if not at:
            print(f"noise gain {g:g}: no body stood")
            continue
        spread = sorted(r["slow_spread_deg"] for r in at)
        print(f"noise gain {g:g}: wander holds for {sum(r['slow_wander_holds'] for r in at)} "
              f"of {len(at)} bodies; spread {spread[0]:.1f}-{spread[-1]:.1f} deg, both ways "
              f"{max(r['slow_both_ways_share'] for r in at):.2f} at most, switches (median) "
              f"{max(r['slow_switches_median'] for r in at):g} at most")  # fmt: skip
    print(f"wrote {args.out / 'wander.csv'}")
    return 0
