"""The goal search's command line end to end on a tiny configuration (1 s trials, one
tuning seed per sigma): a generation runs and lands in the store, a resume runs nothing
again, a candidate scored on a Dask cluster gives the same trials as on local workers,
and the map writes its files. Real physics, real worker processes, a real cluster."""

from __future__ import annotations

import csv
import json
import os
import signal
import subprocess
import sys

import yaml

from hopper_sim.science.goal.candidates import load_config

CLI = [sys.executable, "-m", "hopper_sim.science.goal.cli"]


def tiny_config(tmp_path):
    cfg = load_config()
    cfg["duration_s"] = 1.0
    cfg["statements"]["duration_s"] = 1.0
    cfg["statements"]["gate"] = 1e9  # every candidate swept
    cfg["seeds"]["tuning_trials"] = [1000]
    cfg["optimizer"]["population"] = 2
    path = tmp_path / "cfg.yaml"
    path.write_text(yaml.safe_dump(cfg))
    return path


def cli(*args):
    out = subprocess.run([*CLI, *args], capture_output=True, text=True, timeout=600)
    assert out.returncode == 0, out.stderr[-2000:]
    return out.stdout


def trial_rows(path):
    rows = [json.loads(line) for line in path.read_text().splitlines()]
    return {(r["sigma"], r["seed"]): r for r in rows if r["kind"] == "trial"}


def test_search_resume_dask_and_map(tmp_path):
    from distributed import LocalCluster

    cfg, out = tiny_config(tmp_path), tmp_path / "search"
    common = ["--out", str(out), "--config", str(cfg)]
    cli("search", *common, "--generations", "1", "--jobs", "2")
    store = out / "trials.jsonl"
    lines = store.read_text().splitlines()
    rows = list(csv.DictReader(open(out / "evaluations.csv")))
    assert len(rows) == 2 and all(r["goal_total"] for r in rows)
    n = len(load_config()["sigmas"])  # the paper's four and the axis past them
    assert sum(json.loads(x)["kind"] == "trial" for x in lines) == 2 * n  # 2 bodies, n sigmas
    assert sum(json.loads(x)["kind"] == "control" for x in lines) == 2 * n  # each beside
    cli("search", *common, "--generations", "1", "--jobs", "2", "--resume")
    assert store.read_text().splitlines() == lines  # nothing ran again

    local = tmp_path / "local"
    text = cli("score", "--out", str(local), "--config", str(cfg), "--candidate", "start",
               "--jobs", "2")  # fmt: skip
    assert "sigma 150: the feedback's advantage over its control" in text
    with LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1", dashboard_address=None
    ) as cluster:
        remote = tmp_path / "dask"
        cli("score", "--out", str(remote), "--config", str(cfg), "--candidate", "start",
            "--dask-scheduler", cluster.scheduler_address)  # fmt: skip
    got, want = trial_rows(remote / "trials.jsonl"), trial_rows(local / "trials.jsonl")
    assert len(got) == n and got == want

    text = cli("map", *common, "--points", "2", "--steps", "2", "--jobs", "2")
    assert "sigma 150 beats sigma 50 on" in text and "influence on the contrast" in text
    mapped = list(csv.DictReader(open(out / "map.csv")))
    assert [r["part"] for r in mapped] == ["volume"] * 2 + ["slice"] * 4
    assert all(r["d_avg_m"] for r in mapped) and (out / "map.png").stat().st_size > 0


def long_search(tmp_path):
    """A search whose trials take seconds each (250 s of sim time; the 14 of its one
    generation, 2 bodies x 7 sigmas, over a minute on two cores), started in the
    background: (the process, its store)."""
    tmp_path.mkdir(parents=True)
    cfg = yaml.safe_load(tiny_config(tmp_path).read_text())
    cfg["duration_s"] = 250.0
    path = tmp_path / "long.yaml"
    path.write_text(yaml.safe_dump(cfg))
    out = tmp_path / "search"
    args = ["search", "--out", str(out), "--config", str(path), "--generations", "1"]
    proc = subprocess.Popen(
        [*CLI, *args, "--jobs", "2"], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
    )
    return proc, out / "trials.jsonl"


def test_a_signal_stops_the_search_and_its_workers_at_once(tmp_path):
    """SIGINT, SIGTERM and SIGKILL of a search (one search each) once its trials run: it
    ends at once, not after the trials it had submitted (exit 130 and one line for the
    first two); none of its workers is left running; its store loads for a resume."""
    from conftest import wait_for
    from process_helpers import alive, children

    from hopper_sim.science.goal.store import TrialStore

    for sig in (signal.SIGINT, signal.SIGTERM, signal.SIGKILL):
        proc, store = long_search(tmp_path / sig.name)
        workers: set[int] = set()
        try:
            wait_for(lambda p=proc: len(children(p.pid)) >= 2, 60, "the two workers")
            workers = children(proc.pid)
            # the 2 bodies' statements and proxies are in: the 8 trials are submitted
            wait_for(
                lambda s=store: s.exists() and len(s.read_text().splitlines()) >= 4,
                120,
                "the short tasks",
            )
            proc.send_signal(sig)
            _, err = proc.communicate(timeout=20)  # the submitted trials: about 40 s
        finally:
            if proc.poll() is None:
                proc.kill()
                proc.wait()
        try:
            wait_for(lambda w=workers: not any(map(alive, w)), 20, f"workers gone ({sig.name})")
        finally:  # a failing run leaves nothing behind either
            for pid in filter(alive, workers):
                os.kill(pid, signal.SIGKILL)
        if sig is not signal.SIGKILL:
            assert proc.returncode == 130, (sig.name, err[-2000:])
            last = err.strip().splitlines()[-1]
            assert last == "hopper-goal-search: stopped before its work was done", err[-2000:]
        kinds = {k[1] for k in TrialStore(store).rows}
        assert kinds == {"statements", "proxies"}, (sig.name, kinds)  # no trial had ended
