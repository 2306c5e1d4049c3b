"""run_demo.py as a user runs it: one trial, a noise sweep (threads and Dask), the
characterization, and Ctrl-C."""

from __future__ import annotations

import csv
import itertools
import math
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
import yaml
from conftest import wait_for
from process_helpers import (
    DEMO,
    GRAPH_PROCESSES,
    alive,
    children,
    descendants,
    exit_codes,
    finish,
    run_to_end,
    start_demo_trial,
)

from hopper_sim.analysis.trials import load_trial
from hopper_sim.common import contract
from hopper_sim.common.contract import ExitCode
from hopper_sim.common.seeds import trial_seed
from hopper_sim.launch.campaign import LOCK_FILE, OUTCOME_FILE
from hopper_sim.recording.bag_reader import read_bag


def run_demo(*args, timeout=600):
    return subprocess.run([*DEMO, *args], capture_output=True, text=True, timeout=timeout)


def read_csv(path: Path) -> list[dict]:
    with open(path) as f:
        return list(csv.DictReader(f))


def test_short_trial_end_to_end(tmp_path):
    run = tmp_path / "trial"
    out = run_demo("--duration", "20", "--sigma", "150", "--seed", "3", "--bag", str(run))
    assert out.returncode == 0, out.stderr
    assert "readings 401" in out.stdout and "t = " in out.stdout  # summary and progress
    assert (run / "trajectory.png").stat().st_size > 10_000
    trial = load_trial(run)
    assert trial.report.complete and trial.metrics.readings == 401
    assert trial.custom["seed"] == "3" and trial.custom["sigma"] == "150.0"
    assert len(trial.omega) >= 400 and trial.xy


def test_lean_streams_record_the_same_trial_without_the_viewer_topics(tmp_path):
    """--streams lean: the same readings byte for byte (the tip sample and the viewers'
    topics only read the body), one tip state per control period, no frames or markers,
    and the bag check holds the lean bag to its own counts."""
    runs = {}
    for streams in ("full", "lean"):
        runs[streams] = tmp_path / streams
        args = ("--duration", "5", "--seed", "3", "--streams", streams, "--quiet")
        out = run_demo(*args, "--bag", str(runs[streams]))
        assert out.returncode == 0, out.stderr
        assert "bag check: ok" in out.stdout, out.stdout
    topics = {}
    for streams, run in runs.items():
        topics[streams] = {}
        for m in read_bag(run):
            topics[streams].setdefault(m.topic.name, []).append(m.data)
    full, lean = topics["full"], topics["lean"]
    for name in (contract.POSE, contract.GOAL_DISTANCE, contract.ASM_STATE, contract.ROTOR_STATE):
        assert lean[name] == full[name], name
    assert len(lean[contract.TIP_STATE]) == 100 and len(full[contract.TIP_STATE]) == 500
    viewers = {contract.MARKERS, contract.JOINT_STATES, contract.TF, contract.TF_STATIC}
    assert viewers <= set(full) and not viewers & set(lean)
    bad = run_demo(
        "--streams", "lean", "--experiment", "characterize", "--out", str(tmp_path / "c")
    )
    assert bad.returncode == 2 and len(bad.stderr.strip().splitlines()) == 1
    assert "Fig. 4" in bad.stderr and not (tmp_path / "c").exists()


def test_noise_sweep_two_by_two_jobs_2_and_resume(tmp_path):
    out_dir = tmp_path / "sweep"
    args = (
        "--experiment",
        "noise-sweep",
        "--sigmas",
        "50,200",
        "--trials",
        "2",
        "--duration",
        "3",
        "--jobs",
        "2",
        "--out",
        str(out_dir),
        "--quiet",
    )
    out = run_demo(*args)
    assert out.returncode == 0, out.stderr
    rows = read_csv(out_dir / "summary.csv")
    assert len(rows) == 4
    for r in rows:
        assert int(r["seed"]) == trial_seed(float(r["sigma"]), int(r["trial"]))
        assert float(r["duration_s"]) == 3.0 and r["unstable"] == "0"  # no strike in 3 s
    for fig in ("fig9_noise.png", "fig10_density.png"):
        assert (out_dir / fig).stat().st_size > 10_000
    stamps = {p: p.stat().st_mtime_ns for p in out_dir.glob(f"*/{OUTCOME_FILE}")}
    assert len(stamps) == 4
    outcomes = [yaml.safe_load(p.read_text()) for p in stamps]
    spans = sorted((o["wall_start_s"], o["wall_end_s"]) for o in outcomes)
    # --jobs 2: two workers, and two graphs at once, not one after the other. Not every
    # run need overlap another: the worker that is ahead takes the next trial, and may
    # take three of the four while the other still runs its first.
    assert len({o["ran_on"]["process"] for o in outcomes}) == 2, outcomes
    assert any(a0 < b1 and b0 < a1 for (a0, a1), (b0, b1) in itertools.pairwise(spans)), spans
    again = run_demo(*args)  # resumable: complete trials are not run again
    assert again.returncode == 0, again.stderr
    assert {p: p.stat().st_mtime_ns for p in stamps} == stamps


def test_noise_sweep_on_a_dask_local_cluster(tmp_path):
    from distributed import LocalCluster

    with LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1", dashboard_address=None
    ) as cluster:
        out = run_demo(
            "--experiment",
            "noise-sweep",
            "--sigmas",
            "100",
            "--trials",
            "2",
            "--duration",
            "2",
            "--dask-scheduler",
            cluster.scheduler_address,
            "--out",
            str(tmp_path / "dask"),
            "--quiet",
        )
        workers = set(cluster.scheduler_info["workers"])
    assert out.returncode == 0, out.stderr
    rows = read_csv(tmp_path / "dask" / "summary.csv")
    assert sorted(r["trial"] for r in rows) == ["0", "1"]
    for r in rows:
        assert float(r["duration_s"]) == 2.0 and "partial" not in r["bag"]
    runs = [p for p in (tmp_path / "dask").glob("sigma*") if p.is_dir()]
    assert len(runs) == 2
    for run in runs:
        # proof of work: a worker of this cluster ran it, in its own temporary directory,
        # and the files came back
        ran_on = yaml.safe_load((run / OUTCOME_FILE).read_text())["ran_on"]
        assert ran_on["worker"] in workers, (ran_on, workers)
        rec = yaml.safe_load((run / "params" / f"{contract.RECORDER_NODE}.yaml").read_text())
        assert "hopper-trial-" in rec[contract.RECORDER_NODE]["ros__parameters"]["bag_path"]
        # checked and summarised there too, Fig. 8 drawn there and brought back with them
        outcome = yaml.safe_load((run / OUTCOME_FILE).read_text())
        assert outcome["bag_check"] == "ok" and "summary" in outcome, outcome
        assert (run / "trial_series.npz").is_file()
        assert (run.parent / f"{run.name}_trajectory.png").stat().st_size > 10_000
    from hopper_sim.analysis.campaign_analysis import analyse

    analyse(tmp_path / "dask", tmp_path / "reread", figures=False)  # the bags read back
    reread = read_csv(tmp_path / "reread" / "summary.csv")
    assert [{k: v for k, v in r.items() if k != "bag"} for r in rows] == [
        {k: v for k, v in r.items() if k != "bag"} for r in reread
    ]


def _rows_but_the_bag(rows: list[dict]) -> list[dict]:
    def same(v):  # NaN == NaN here
        return "nan" if isinstance(v, float) and math.isnan(v) else v

    return [{k: same(v) for k, v in r.items() if k != "bag"} for r in rows]


def test_trials_in_a_long_lived_worker_give_the_summaries_of_a_process_each(tmp_path):
    """The same jobs as one composed process a trial, their bags analysed after the
    campaign (the reference), and in one long-lived worker (--jobs 1: both trials in one
    process, each on a domain of its own), summarised as they ended: every summary.csv
    row the same in every column but the bag's path, and the same as its bag's when read
    back; every bag checked once, ok; each trial's phases recorded."""
    from hopper_sim.analysis.campaign_analysis import analyse
    from hopper_sim.common.contract import Composition
    from hopper_sim.launch.campaign import noise_sweep_jobs, run_campaign

    jobs = noise_sweep_jobs([100.0, 200.0], 1, 5.0)
    for job in jobs:
        job.composition, job.figure = Composition.COMPOSED, True
    old, new = tmp_path / "old", tmp_path / "new"
    before = run_campaign(jobs, old, 2, workers=False)
    # a process a trial summarises it from its bag as it ends, and draws its Fig. 8
    assert all("summary" in o for o in before), before
    drawn = [(old / f"{j.name}_trajectory.png").stat().st_size for j in jobs]
    assert min(drawn) > 10_000
    from_outcomes = analyse(old, tmp_path / "known", known={old / o["name"]: o for o in before})
    reference = analyse(old, old)  # every bag read back
    outcomes = run_campaign(jobs, new, 1)
    known = {new / o["name"]: o for o in outcomes}
    assert all("summary" in o for o in outcomes), outcomes
    rows = analyse(new, new, known=known)
    reread = analyse(new, tmp_path / "reread", figures=False)
    assert len(rows) == 2 and _rows_but_the_bag(rows) == _rows_but_the_bag(reference)
    assert _rows_but_the_bag(from_outcomes) == _rows_but_the_bag(reference)
    assert _rows_but_the_bag(reread) == _rows_but_the_bag(rows)
    assert [r["bag"] for r in rows] == sorted(str(new / j.name) for j in jobs)
    old_csv, new_csv = (read_csv(d / "summary.csv") for d in (old, new))
    assert [{k: v for k, v in r.items() if k != "bag"} for r in new_csv] == [
        {k: v for k, v in r.items() if k != "bag"} for r in old_csv
    ]
    assert [o["bag_check"] for o in before + outcomes] == ["ok"] * 4
    ran_on = [o["ran_on"] for o in outcomes]
    assert ran_on[0]["process"] == ran_on[1]["process"]  # one worker ran both
    assert ran_on[0]["domain_id"] != ran_on[1]["domain_id"]  # each on its own domain
    first, second = (o["phases_s"] for o in outcomes)
    assert "worker_start_s" in first and "worker_start_s" not in second
    assert {"startup_s", "settle_s", "trial_loop_s", "close_s", "check_s", "summary_s",
            "figure_s", "campaign_s"} <= set(second)  # fmt: skip
    for job in jobs:
        assert (new / f"{job.name}_trajectory.png").stat().st_size > 10_000
    for fig in ("fig9_noise.png", "fig10_density.png"):
        assert (new / fig).stat().st_size > 10_000


def test_a_worker_killed_mid_trial_fails_that_trial_alone(tmp_path):
    """SIGKILL of a campaign's worker during its trial: that trial failed (the worker's
    log tail in its outcome), the next one runs on a new worker and finishes, and the
    campaign leaves nothing running."""
    import threading

    from hopper_sim.common.contract import Composition
    from hopper_sim.launch.campaign import Job, run_campaign

    jobs = [Job(f"run{k}", "asm", {"asm": {"seed": k}, "sim": {"duration_s": d}},
                composition=Composition.COMPOSED) for k, d in ((0, 250.0), (1, 2.0))]  # fmt: skip
    out = tmp_path / "killed"
    done: list = []
    # what earlier tests left to this process (a pool's helper processes...)
    before = {k for k in descendants(os.getpid()) if alive(k)}

    def started() -> list[int]:
        return [k for k in descendants(os.getpid()) if alive(k) and k not in before]

    campaign = threading.Thread(target=lambda: done.extend(run_campaign(jobs, out, 1)))
    campaign.start()
    try:
        log = out / "run0" / "logs" / "composed.log"
        wait_for(lambda: log.exists() and "starting trial" in log.read_text(), 120, "trial 0")
        (worker,) = started()  # a composed trial runs inside its worker: no child of it
        os.kill(worker, signal.SIGKILL)
    finally:
        campaign.join(300)
    assert not campaign.is_alive() and not started()
    first, second = sorted(done, key=lambda o: o["name"])
    assert first["status"] == "failed" and first["exit_codes"] == {"composed": -9}, first
    assert "log_tail" in first and second["status"] == "finished", second
    assert second["bag_check"] == "ok" and second["ran_on"]["process"] != worker


@pytest.mark.parametrize(
    "composition, says",
    [
        ("composed", "worker0 gave no reply within 3 s"),  # in a campaign's worker
        ("processes", "run0 did not end within 3 s"),
    ],  # fmt: skip
)
def test_a_trial_past_its_deadline_fails_alone_stopped_by_pid(
    composition, says, tmp_path, monkeypatch
):
    """A trial that does not end by its deadline (here 3 s for a 250 s trial) is stopped
    by pid (its worker, or its graph's processes) and fails, its outcome saying why; the
    next trial runs and finishes (composed: on a new worker); the campaign leaves nothing
    running. The deadline itself is generous: a 250 s trial's is over an hour."""
    from hopper_sim.common.contract import Composition
    from hopper_sim.launch import campaign as cp
    from hopper_sim.launch import job_run

    specs = ((0, 250.0), (1, 2.0))
    jobs = [cp.Job(f"run{k}", "asm", {"asm": {"seed": k}, "sim": {"duration_s": d}},
                   composition=Composition(composition)) for k, d in specs]  # fmt: skip
    assert cp.trial_deadline_s(jobs[0]) > 3600.0
    deadline = lambda job: 3.0 if job.name == "run0" else 300.0  # noqa: E731
    monkeypatch.setattr(job_run, "trial_deadline_s", deadline)
    before = {k for k in descendants(os.getpid()) if alive(k)}
    done = cp.run_campaign(jobs, tmp_path / "hung", 1)
    assert not [k for k in descendants(os.getpid()) if alive(k) and k not in before]
    first, second = sorted(done, key=lambda o: o["name"])
    assert first["status"] == "failed" and first["log_tail"].startswith(says), first
    assert second["status"] == "finished" and second["bag_check"] == "ok", second
    if composition == "composed":
        assert second["ran_on"]["process"] != first["ran_on"]["process"]


def test_characterize_through_the_graph(tmp_path):
    out = run_demo(
        "--experiment",
        "characterize",
        "--omegas",
        "10,45",
        "--duration",
        "10",
        "--out",
        str(tmp_path / "char"),
        "--quiet",
    )
    assert out.returncode == 0, out.stderr
    rows = read_csv(tmp_path / "char" / "characterization.csv")
    assert [float(r["omega_rad_s"]) for r in rows] == [10.0, 45.0]
    # through the graph (lockstep, recorded, analysed from the bags) as on the physics
    # core alone: the same numbers
    from hopper_sim.body.robot_params import load_robot_params
    from hopper_sim.science.constant_omega import run_constant

    for r in rows:
        core = run_constant(load_robot_params(), float(r["omega_rad_s"]), 10.0)
        assert r["unstable"] == "0" and not core["unstable"]
        for key in ("amp_x_m", "amp_z_m", "D_m_m", "sigma_theta_rad", "heading_rate_rad_s"):
            # the CSV keeps 6 significant digits
            assert float(r[key]) == pytest.approx(core[key], rel=1e-5, abs=1e-12), key
    assert float(rows[1]["D_m_m"]) > 100 * float(rows[0]["D_m_m"])  # still vs fast band
    for fig in ("fig4_tip_amplitudes.png", "fig5_trajectories.png", "fig6_motion.png"):
        assert (tmp_path / "char" / fig).exists()


def test_grid_over_k_reports_the_best_setting_from_the_bags(tmp_path):
    out_dir = tmp_path / "grid"
    out = run_demo(
        "--experiment",
        "grid",
        "--sigmas",
        "150",
        "--grid",
        "k=0.5,2",
        "--trials",
        "1",
        "--duration",
        "3",
        "--jobs",
        "2",
        "--out",
        str(out_dir),
        "--quiet",
    )
    assert out.returncode == 0, out.stderr
    cells = read_csv(out_dir / "grid.csv")
    assert sorted(float(c["k"]) for c in cells) == [0.5, 2.0]
    assert all(c["trials"] == "1" and float(c["sigma"]) == 150.0 for c in cells)
    # best first, and the best is what run_demo names
    assert float(cells[0]["mean_distance_m"]) <= float(cells[1]["mean_distance_m"])
    assert f"k = {float(cells[0]['k']):g}:" in out.stdout
    rows = read_csv(out_dir / "summary.csv")
    # the two k share their noise (common random numbers): same seed, k from the bag
    assert len({r["seed"] for r in rows}) == 1 and {r["k"] for r in rows} == {"0.5", "2"}
    assert (out_dir / "fig_grid.png").stat().st_size > 10_000


def test_a_noise_sweep_with_controls_reports_the_feedbacks_advantage(tmp_path):
    """--control: each trial's control through the graph beside it (A held at k/d0), the
    arms read back from the bags' labels, the advantage paired by trial."""
    out_dir = tmp_path / "guided"
    out = run_demo("--experiment", "noise-sweep", "--control", "--sigmas", "150",
                   "--trials", "2", "--duration", "3", "--jobs", "2", "--out", str(out_dir),
                   "--quiet")  # fmt: skip
    assert out.returncode == 0, out.stderr
    rows = read_csv(out_dir / "summary.csv")
    assert sorted((r["trial"], r["control"]) for r in rows) == [
        ("0", "0"), ("0", "1"), ("1", "0"), ("1", "1")]  # fmt: skip
    assert len({r["seed"] for r in rows}) == 2  # an arm's pair shares its noise
    by = {(r["trial"], r["control"]): float(r["mean_distance_m"]) for r in rows}
    (adv,) = read_csv(out_dir / "advantage.csv")
    d = [by[(t, "1")] - by[(t, "0")] for t in ("0", "1")]
    assert int(adv["pairs"]) == 2
    assert float(adv["advantage_m"]) == pytest.approx(sum(d) / 2, abs=1e-5)  # cells: 6 digits
    assert "the feedback's advantage" in out.stdout
    cells = read_csv(out_dir / "grid.csv")
    assert sorted(c["control"] for c in cells) == ["0", "1"]
    control_bag = next(out_dir.glob("sigma150_control_trial00/**/metadata.yaml")).parent
    assert next(read_bag(control_bag), None) is not None  # a graph of its own, recorded


def test_control_needs_a_campaign_that_has_one(tmp_path):
    out = run_demo("--control", "--experiment", "characterize", "--out", str(tmp_path / "c"))
    assert out.returncode == 2 and "--control" in out.stderr
    assert len(out.stderr.strip().splitlines()) == 1 and not (tmp_path / "c").exists()


def test_attractors_auto_from_a_characterization(tmp_path):
    char = tmp_path / "characterization.csv"
    fields = ["omega_rad_s", "D_m_m", "sigma_theta_rad", "unstable"]
    # still 0-15, turning 20-30, straight 35-45, unstable from 50
    table = [(w, 0.0002, 1.0, 0) for w in (0, 5, 10, 15)]
    table += [(w, 0.002, 1.2, 0) for w in (20, 25, 30)]
    table += [(w, 0.01, 0.1, 0) for w in (35, 40, 45)]
    table += [(w, math.nan, math.nan, 1) for w in (50, 55)]
    with open(char, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(fields)
        w.writerows(table)
    run = tmp_path / "trial"
    out = run_demo(
        "--duration", "1", "--attractors", "auto", "--characterization", str(char),
        "--bag", str(run), "--quiet",
    )  # fmt: skip
    assert out.returncode == 0, out.stderr
    assert "attractors [25.0, 40.0] rad/s" in out.stdout
    assert yaml.safe_load(load_trial(run).custom["attractors_rad_s"]) == [25.0, 40.0]
    char.write_text("omega_rad_s,D_m_m,sigma_theta_rad,unstable\n10,0.0001,1,0\n")
    bad = run_demo("--attractors", "auto", "--characterization", str(char), "--quiet")
    assert bad.returncode == 2 and "fewer than two behavioural bands" in bad.stderr
    assert "Traceback" not in bad.stderr and len(bad.stderr.strip().splitlines()) == 1


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
@pytest.mark.parametrize("composition", ["processes", "composed"])
def test_signal_stops_every_child_and_keeps_a_readable_bag(tmp_path, sig, composition):
    run = tmp_path / "stopped"
    demo = start_demo_trial(run, composition=composition)
    kids = children(demo.pid)
    t0 = time.monotonic()
    demo.send_signal(sig)
    while any(alive(k) for k in kids) and time.monotonic() - t0 < 5.0:
        time.sleep(0.02)
    stopped_s = time.monotonic() - t0
    out, err = finish(demo, 30)  # then run_demo summarises the bag and draws its figure
    logs = "\n".join(p.read_text()[-1500:] for p in (run / "logs").glob("*.log"))
    assert stopped_s < 5.0, f"the nodes took {stopped_s:.1f} s to stop\n{out}\n{err}\n{logs}"
    assert demo.returncode == ExitCode.INTERRUPTED, err
    assert set(exit_codes(out).values()) == {0}, out + logs  # every node closed cleanly
    trial = load_trial(run)
    assert trial.report.complete and trial.metrics.readings > 0  # MCAP footer: complete
    meta = yaml.safe_load((run / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    counts = {
        t["topic_metadata"]["name"]: t["message_count"] for t in meta["topics_with_message_count"]
    }
    actual: dict[str, int] = {}
    for m in read_bag(run):
        actual[m.topic.name] = actual.get(m.topic.name, 0) + 1
    # metadata lists every topic recorded, with 0 for those that had no message yet
    assert set(actual) <= set(counts)
    assert counts == {t: actual.get(t, 0) for t in counts}


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
def test_a_signal_stops_the_tools_that_wait_for_others(tmp_path, graph, sig):
    """run_demo waiting for an outside controller (``--controller none``, up to an hour)
    and the standalone Foxglove bridge (until stopped) end on SIGINT or SIGTERM: run_demo
    exits 130 (interrupted), the bridge 0 (a node's clean stop), every process gone."""
    run = tmp_path / "run"
    demo = subprocess.Popen(
        [*DEMO, "--controller", "none", "--no-record", "--bag", str(run), "--quiet"],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
    )  # fmt: skip
    try:
        sim_log = run / "logs" / "sim.log"
        wait_for(
            lambda: sim_log.exists() and "waiting for a controller" in sim_log.read_text(),
            90,
            "the simulator to wait for a controller",
        )
        kids = children(demo.pid)
        demo.send_signal(sig)
        wait_for(lambda: not any(alive(k) for k in kids), 10, "run_demo's nodes to stop")
    finally:
        out, err = finish(demo, 30)
    assert demo.returncode == ExitCode.INTERRUPTED, out + err
    assert set(exit_codes(out).values()) == {0}, out + err
    code = "import sys; from hopper_sim.nodes.foxglove_bridge import standalone; "
    code += "sys.exit(standalone(['--port', '0']))"
    bridge = graph.start("foxglove", [sys.executable, "-c", code])
    wait_for(lambda: "Foxglove: open" in bridge.log_path.read_text(), 60, "the bridge to serve")
    bridge.popen.send_signal(sig)
    wait_for(lambda: bridge.returncode() is not None, 10, "the bridge to stop")
    assert bridge.returncode() == 0, bridge.log_tail()


@pytest.mark.parametrize("composition", ["processes", "composed"])
def test_sigint_stops_a_running_campaign_and_its_graphs(tmp_path, composition):
    out_dir = tmp_path / "stopped"
    demo = subprocess.Popen(
        [
            *DEMO,
            "--experiment",
            "noise-sweep",
            "--sigmas",
            "100",
            "--trials",
            "4",
            "--duration",
            "250",
            "--jobs",
            "2",
            "--out",
            str(out_dir),
            "--composition",
            composition,
            "--quiet",
        ],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    per_graph = GRAPH_PROCESSES[composition][0]
    try:
        wait_for(lambda: len(descendants(demo.pid)) >= 2 * per_graph, 90, "two graphs")
        kids = descendants(demo.pid)
        demo.send_signal(signal.SIGINT)
    finally:
        _out, err = finish(demo)
    assert demo.returncode == 130, err
    assert "rerun to resume" in err
    assert not [k for k in kids if alive(k)]
    assert not list(out_dir.glob(f"*/{OUTCOME_FILE}"))  # nothing marked complete


def test_a_complete_run_with_other_parameters_is_stale(tmp_path):
    from hopper_sim.launch.campaign import Job, is_complete, job_digest

    job = Job("sigma150_trial00", "asm", {"asm": {"sigma": 150.0, "seed": 1}})
    run = tmp_path / job.name
    run.mkdir()
    (run / OUTCOME_FILE).write_text(
        yaml.safe_dump({"name": job.name, "status": "finished", "digest": job_digest(job)})
    )
    assert is_complete(run, job)
    other = Job(job.name, "asm", {"asm": {"sigma": 150.0, "seed": 1, "k": 2.0}})
    assert not is_complete(run, other)
    model = tmp_path / "robot.yaml"  # the same job on another body is stale too
    from hopper_sim.body.robot_params import DEFAULT_ROBOT_YAML

    model.write_text(
        DEFAULT_ROBOT_YAML.read_text().replace("body_mass_kg: 0.331", "body_mass_kg: 0.35")
    )
    moved = Job(job.name, "asm", {**job.overrides, "sim": {"model_file": str(model)}})
    assert not is_complete(run, moved)


def test_a_stopped_campaign_resumes_with_the_trials_it_had_not_finished(tmp_path):
    """SIGINT once the first of three trials (--jobs 1) is complete; the rerun runs the
    other two and leaves the finished one as it was."""
    out_dir = tmp_path / "resume"
    args = ["--experiment", "noise-sweep", "--sigmas", "100", "--trials", "3",
            "--duration", "3", "--jobs", "1", "--out", str(out_dir), "--quiet"]  # fmt: skip
    demo = subprocess.Popen(
        [*DEMO, *args], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
    )
    try:
        first = wait_for(lambda: list(out_dir.glob(f"*/{OUTCOME_FILE}")), 120, "a finished trial")
        demo.send_signal(signal.SIGINT)
    finally:
        _out, err = finish(demo)
    assert demo.returncode == 130, err
    done = {p: p.stat().st_mtime_ns for p in out_dir.glob(f"*/{OUTCOME_FILE}")}
    assert first[0] in done and len(done) < 3
    again = run_demo(*args)
    assert again.returncode == 0, again.stderr
    after = {p: p.stat().st_mtime_ns for p in out_dir.glob(f"*/{OUTCOME_FILE}")}
    assert len(after) == 3 and all(after[p] == t for p, t in done.items())
    assert len(read_csv(out_dir / "summary.csv")) == 3


def tree(root: Path) -> dict[str, tuple[int, int]]:
    """Every path under ``root`` with its size and modification time (ns)."""
    return {str(p.relative_to(root)): (p.lstat().st_size, p.lstat().st_mtime_ns)
            for p in root.rglob("*")}  # fmt: skip


def signal_family(pid: int, sig: int) -> set[int]:
    """``sig`` to ``pid`` first (so it starts no more), then to every process it started."""
    os.kill(pid, sig)
    family = descendants(pid)
    for k in family:
        try:
            os.kill(k, sig)
        except ProcessLookupError:
            pass  # ended meanwhile
    return family


TINY_SWEEP = ["--experiment", "noise-sweep", "--sigmas", "100", "--trials", "2",
              "--duration", "1", "--jobs", "2", "--quiet"]  # fmt: skip


def test_a_second_campaign_into_a_held_out_dir_is_refused_and_touches_nothing(tmp_path):
    """The same sweep started twice into one --out: the second says so in one line, exit 2,
    and changes nothing (the first and its graphs are stopped meanwhile, so the tree is
    still); the first, continued, finishes both trials."""
    out_dir = tmp_path / "shared"
    args = [*TINY_SWEEP, "--out", str(out_dir)]
    first = subprocess.Popen(
        [*DEMO, *args], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
    )
    try:
        wait_for(lambda: descendants(first.pid), 90, "the first campaign's graph")
        signal_family(first.pid, signal.SIGSTOP)
        try:
            before = tree(out_dir)
            second = run_demo(*args, timeout=120)
            after = tree(out_dir)
        finally:
            signal_family(first.pid, signal.SIGCONT)
    finally:
        _out, err = finish(first, 180)
    assert second.returncode == 2, second.stderr
    assert len(second.stderr.strip().splitlines()) == 1, second.stderr
    assert "held by another campaign" in second.stderr and f"pid {first.pid}" in second.stderr
    assert after == before
    assert first.returncode == 0, err
    assert len(read_csv(out_dir / "summary.csv")) == 2
    for p in out_dir.glob(f"*/{OUTCOME_FILE}"):
        assert yaml.safe_load(p.read_text())["status"] == "finished"


def test_a_campaign_killed_holding_its_out_dir_does_not_block_its_rerun(tmp_path):
    """SIGKILL leaves the lock file but not the lock: the rerun resumes and completes."""
    out_dir = tmp_path / "killed"
    args = [*TINY_SWEEP, "--out", str(out_dir)]
    first = subprocess.Popen(
        [*DEMO, *args], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
    )
    lock = out_dir / LOCK_FILE
    try:
        wait_for(lambda: descendants(first.pid), 90, "the campaign's graph")
        assert lock.read_text().strip() == str(first.pid)
        family = descendants(first.pid)
        first.kill()
        first.wait()
        wait_for(lambda: not [k for k in family if alive(k)], 30, "the killed campaign's graphs")
    finally:
        finish(first)  # kills what is left, if a wait failed
    again = run_demo(*args, timeout=300)
    assert again.returncode == 0, again.stderr
    assert lock.exists() and len(read_csv(out_dir / "summary.csv")) == 2


UNSTABLE_BODY = Path(__file__).resolve().parents[1] / "data" / "unstable_robot.yaml"


def test_an_unstable_body_ends_the_trial_unstable_end_to_end(tmp_path):
    """A body whose motor strikes the ground at 10 rad/s (tests/data/unstable_robot.yaml):
    PHASE_UNSTABLE naming the link, the trial ends early, the live metrics, the offline
    summary and the bag check all say so."""
    from hopper_sim.analysis.trials import summary_row
    from hopper_sim.launch.trial_runner import TrialSpec
    from hopper_sim.recording.bag_check import Verdict, check

    spec = TrialSpec(
        run_dir=tmp_path / "run",
        controller="constant",
        overrides={
            "sim": {"duration_s": 60.0, "model_file": str(UNSTABLE_BODY)},
            "constant": {"omega_rad_s": 10.0},
        },  # fmt: skip
    )
    codes, _ = run_to_end(spec)
    assert codes == {"recorder": 0, "constant": 0, "sim": 0}, codes
    t = load_trial(spec.run_dir)
    row = summary_row(t)
    assert row["unstable"] and 0 < row["unstable_time_s"] < 60.0
    assert t.metrics.readings < round(60.0 / 0.05)  # ended early
    msgs = {m.topic.name: m for m in read_bag(spec.run_dir)}  # the last of each topic
    from rclpy.serialization import deserialize_message

    from hopper_interfaces_msgs.msg import TrialMetrics, TrialStatus

    status = deserialize_message(msgs[contract.TRIAL_STATUS].data, TrialStatus)
    assert status.phase == TrialStatus.PHASE_UNSTABLE
    assert re.search(r"(motor|rotor|seg\d) touched the ground at t = [\d.]+ s", status.reason)
    assert status.sim_time_s == pytest.approx(row["unstable_time_s"], abs=0.05)
    live = deserialize_message(msgs[contract.TRIAL_METRICS].data, TrialMetrics)
    assert live.unstable
    result = check(spec.run_dir)
    assert result.verdict is Verdict.ENDED_EARLY and not result.verdict.verified, result


def test_bench_smoke_prints_every_row_and_loses_nothing():
    """hopper-bench on a tiny input (2 s runs, no campaign): every real-time factor, their
    ratios and the recorder's counts, nothing dropped with the full or the lean streams,
    as processes or composed."""
    out = subprocess.run(
        [sys.executable, "-m", "hopper_sim.bench.bench", "--duration", "2", "--campaign", "",
         "--repeats", "1", "--calibration-jobs", "0", "--goal-jobs", "0", "--sweep-trials", "0"],
        # row 9: tests/unit/test_calibrate.py; row 10: tests/graph/test_goal_search.py; row
        # 11: the next test
        capture_output=True, text=True, timeout=300,
    )  # fmt: skip
    assert out.returncode == 0, out.stderr
    rtf = {}
    for line in out.stdout.splitlines():
        m = re.match(r"(\d[a-z]*) (.+?)\s{2,}([\d.]+)$", line)
        if m:
            rtf[m.group(1)] = float(m.group(3))
    assert sorted(rtf) == ["1", "2", "2p", "3", "4", "4c", "4cl", "4l"], out.stdout
    assert all(v > 0 for v in rtf.values()), out.stdout
    # Row 1 times stepSimulation inside the Python-step core's run (row 2p), so it bounds
    # that core; the native core computes its forces inside its own stepSimulation, and on
    # 2 s runs the two come within noise of each other (26.9 vs 28.9 seen), no bound there.
    assert rtf["1"] > rtf["2p"]
    assert "ratios: 2/1 = " in out.stdout and "4cl/2 = " in out.stdout
    shares = re.search(r"physics share of each graph's wall time .*: (.*)", out.stdout)
    assert shares and len(shares.group(1).split(", ")) == 5, out.stdout
    assert all(0 < float(x.split()[1]) < 1 for x in shares.group(1).split(", ")), out.stdout
    assert out.stdout.count("dropped vs expected: none") == 4, out.stdout


def test_the_bench_prints_the_campaign_against_its_floor_and_where_its_time_went():
    """Row 11 on a tiny campaign (2 trials of 3 s, --jobs 2): campaign / floor, and the
    share of every phase of the breakdown, each in [0, 1] but idle, summing to 1; every
    bag checked ok and every summary read as its trial ended; the campaign against its
    trials' own physics, above their loops' (which hold the physics). No timing is
    asserted."""
    out = subprocess.run(
        [sys.executable, "-m", "hopper_sim.bench.bench", "--sweep-only", "--duration", "2",
         "--sweep-core-duration", "2", "--sweep-trials", "1", "--sweep-sigmas", "100,200",
         "--sweep-duration", "3"],
        capture_output=True, text=True, timeout=300,
    )  # fmt: skip
    assert out.returncode == 0, out.stderr
    ratio = re.search(r"^campaign / floor = ([\d.]+)$", out.stdout, re.M)
    assert ratio and float(ratio.group(1)) > 1.0, out.stdout
    line = re.search(r"on its workers \(2 x [\d.]+ s\): (.*); sum ([\d.]+)", out.stdout)
    assert line and line.group(2) == "1.00", out.stdout
    shares = dict(re.fullmatch(r"(.+) (-?[\d.]+)", x).groups() for x in line.group(1).split(", "))
    from hopper_sim.bench.sweep import PHASES

    names = [*PHASES.values(), "run_demo's start", "analysis at the end", "exit", "idle"]
    assert list(shares) == names, shares
    assert all(0.0 <= float(v) <= 1.0 for k, v in shares.items() if k != "idle"), shares
    assert float(shares["trial loop"]) > 0 and float(shares["idle"]) > -0.05, shares
    assert "bag check: ok 2; summaries read as the trials ended: 2 of 2" in out.stdout
    assert "a trial's phases, mean s: trial loop " in out.stdout
    own = re.search(r"physics_s\): [\d.]+ s / 2 = [\d.]+ s; campaign / it = ([\d.]+); "
                    r"the trial loops / it = ([\d.]+)", out.stdout)  # fmt: skip
    assert own and float(own.group(1)) > float(own.group(2)) > 1.0, out.stdout


def test_the_bench_compares_a_graph_with_the_core_on_the_graphs_own_commands(tmp_path):
    """The omegas a graph row hands the bare core are the commands its simulator applied,
    period by period, and the core replays them: its trajectory ends where the graph's
    did (the same physics, bit for bit)."""
    from rclpy.serialization import deserialize_message

    from hopper_interfaces_msgs.msg import GoalDistance, RotorCommand
    from hopper_sim.bench.rows import bench_graph
    from hopper_sim.body.robot_params import load_robot_params
    from hopper_sim.body.simulator import HopperSimulator
    from hopper_sim.common.contract import Composition
    from hopper_sim.nodes.sim_params import sim_config

    run = bench_graph(2.0, "asm", True, tmp_path, composition=Composition.COMPOSED)
    run_dir = next(tmp_path.iterdir())
    commands, last_distance = {}, None
    for m in read_bag(run_dir):
        if m.topic.name == contract.ROTOR_COMMAND:
            cmd = deserialize_message(m.data, RotorCommand)
            commands[cmd.header.stamp.sec * 10**9 + cmd.header.stamp.nanosec] = cmd.omega_rad_s
        elif m.topic.name == contract.GOAL_DISTANCE:
            last_distance = deserialize_message(m.data, GoalDistance).distance_m
    assert len(run["omegas"]) == 40 and len(set(run["omegas"])) > 1
    # the controller answers the last reading too (t = 2 s), which no period applies
    assert run["omegas"] == [commands[t] for t in sorted(commands)][:-1]
    sim = HopperSimulator(load_robot_params(), sim_config(duration_s=2.0))
    try:
        for omega in run["omegas"]:
            sim.advance(omega)
        assert sim.reading().distance_m == last_distance
    finally:
        sim.close()


def test_a_trials_prefix_runs_before_its_node_in_the_same_process(tmp_path):
    """TrialSpec.prefix (as ``ros2 run --prefix``) goes before the node's interpreter and
    execs it: the process the graph watches and stops by pid is the node's (how
    ``hopper-bench --instructions`` runs a trial under callgrind)."""
    import shlex

    from hopper_sim.common.contract import Composition, Status
    from hopper_sim.launch.trial_runner import TrialGraph, TrialSpec

    seen = tmp_path / "prefix_pid"
    prefix = ("sh", "-c", f'echo $$ > {shlex.quote(str(seen))}; exec "$@"', "prefix")
    spec = TrialSpec(run_dir=tmp_path / "run", overrides={"sim": {"duration_s": 0.5}},
                     composition=Composition.COMPOSED, prefix=prefix)  # fmt: skip
    trial = TrialGraph(spec)
    try:
        trial.start()
        outcome = trial.wait()
    finally:
        codes = trial.stop()
    assert outcome.status is Status.FINISHED and set(codes.values()) == {0}, (outcome, codes)
    (node,) = trial.graph.nodes
    assert node.argv[: len(prefix)] == list(prefix) and node.argv[len(prefix)] == sys.executable
    assert int(seen.read_text()) == node.pid
    assert sum(1 for _ in read_bag(spec.run_dir)) > 0
