"""The bench's printing: each row's figures (``bench.rows``) as the lines
``hopper-bench`` prints."""

from __future__ import annotations

from hopper_sim.bench.rows import GRAPH_RUNS, RECORDED, ROWS
from hopper_sim.common.contract import Composition
from hopper_sim.science.calibration.statements import run_duration_s, run_list


def print_goal_score(row: dict) -> None:
    """Row 10's line (``rows.bench_goal_score``)."""
    print(
        f"goal search: one candidate's score ({row['trials']} trials x {row['duration_s']:g} s "
        f"and 5 short runs) in {row['wall_s']:.1f} s on {row['jobs']} workers"
    )


def print_calibration(calibration: dict, cfg: dict, jobs: int) -> None:
    """Row 9: body evaluations per minute with each physics step (nothing if skipped)."""
    if not calibration:
        return
    runs = run_list(cfg)
    sim_s = sum(run_duration_s(cfg, w) for _, w in runs)
    rates = ", ".join(f"{step.value} step {v:.1f}" for step, v in calibration.items())
    print(
        f"calibration: body evaluations per minute on {jobs} workers "
        f"(a body: {len(runs)} runs, {sim_s:g} "
        f"sim s after their settles): {rates}"
    )


def print_campaign(camp: dict, sizes: list[int], duration_s: float) -> None:
    """Row 8: each campaign size's wall time with --jobs 1 and 2, and the speed-up."""
    for n in sizes:
        for comp in Composition:
            one, two = camp[(n, comp, 1)], camp[(n, comp, 2)]
            print(
                f"campaign of {n} x {duration_s:g} s trials, {comp.value}: --jobs 1 "
                f"{one:.1f} s, --jobs 2 {two:.1f} s, speed-up {one / two:.2f}"
            )


def print_table(floor: float, core: float, py_core: float, graphs: dict) -> None:
    rows = [
        *((f"{k} {ROWS[k][0]}", rtf) for k, rtf in (("1", floor), ("2", core), ("2p", py_core))),
        *((f"{k} {ROWS[k][0]}", graphs[k]["rtf"]) for k in GRAPH_RUNS),
    ]
    print(f"\n{'path':42s} {'real-time factor':>16s}")
    for name, rtf in rows:
        print(f"{name:42s} {rtf:16.2f}")
    ratios = ", ".join(f"{k}/2 = {graphs[k]['core_ratio']:.2f}" for k in RECORDED)
    cores = [r["core_rtf"] for r in graphs.values()]
    shares = ", ".join(f"{k} {graphs[k]['physics_share']:.2f}" for k in GRAPH_RUNS)
    print(
        f"\nratios: 2/1 = {core / floor:.2f}, 2/2p = {core / py_core:.2f}, {ratios}, "
        f"3/2 = {graphs['3']['core_ratio']:.2f}\n"
        f"(a graph row: the median of its runs, each against the core just before and "
        f"after it, the core's medians {min(cores):.1f}-{max(cores):.1f}x)\n"
        f"physics share of each graph's wall time (physics s / wall s within a run): "
        f"{shares}"
    )


def print_graphs(graphs: dict) -> None:
    """Where each graph's wall time went, the recorders' rates and losses, memory."""
    for key, r in graphs.items():
        ph, pub, wait = r["split"]
        print(
            f"{ROWS[key][0]}: sim node wall split physics {ph:.2f} s / publishing "
            f"{pub:.2f} s / waiting {wait:.2f} s; round trip median {r['rt_median_ms']:.2f} ms, "
            f"p99 {r['rt_p99_ms']:.2f} ms"
        )
    for key in RECORDED:
        r = graphs[key]
        print(
            f"recorder ({key}): {r['msgs_per_s']:.0f} messages/s, {r['mb_per_s']:.2f} MB/s "
            f"sustained; dropped vs expected: {r['dropped'] or 'none'}"
        )
    for key in ("4", "4c"):
        rss = ", ".join(f"{k} {v / 1024:.0f}" for k, v in graphs[key]["rss_kb"].items())
        print(f"peak RSS (MB), {key}: {rss}")
