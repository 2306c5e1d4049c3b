"""The goal search's command line end to end on a tiny configuration (1 s trials, one
tuning seed per sigma): a generation runs and lands in the store, a resume runs nothing
again, a candidate scored on a Dask cluster gives the same trials as on local workers,
and the map writes its files. Real physics, real worker processes, a real cluster."""

from __future__ import annotations

import csv
import json
import subprocess
import sys

import yaml

from hopper_sim.science.goal_search import load_config

CLI = [sys.executable, "-m", "hopper_sim.science.goal_search"]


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
    assert sum(json.loads(x)["kind"] == "trial" for x in lines) == 2 * 4  # 2 bodies, 4 sigmas
    cli("search", *common, "--generations", "1", "--jobs", "2", "--resume")
    assert store.read_text().splitlines() == lines  # nothing ran again

    local = tmp_path / "local"
    cli("score", "--out", str(local), "--config", str(cfg), "--candidate", "start", "--jobs", "2")
    with LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1", dashboard_address=None
    ) as cluster:
        remote = tmp_path / "dask"
        cli("score", "--out", str(remote), "--config", str(cfg), "--candidate", "start",
            "--dask-scheduler", cluster.scheduler_address)  # fmt: skip
    got, want = trial_rows(remote / "trials.jsonl"), trial_rows(local / "trials.jsonl")
    assert len(got) == 4 and got == want

    text = cli("map", *common, "--points", "2", "--steps", "2", "--jobs", "2")
    assert "sigma 150 beats sigma 50 on" in text and "influence on the contrast" in text
    mapped = list(csv.DictReader(open(out / "map.csv")))
    assert [r["part"] for r in mapped] == ["volume"] * 2 + ["slice"] * 4
    assert all(r["d_avg_m"] for r in mapped) and (out / "map.png").stat().st_size > 0
