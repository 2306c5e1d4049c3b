"""Where a search's tasks run and what they leave: the executor (local workers or a
Dask cluster), the trial store (every finished task, one JSON line each) and the loop
that runs what the store does not hold yet."""

from __future__ import annotations

import contextlib
import json
from concurrent.futures import FIRST_COMPLETED, wait
from pathlib import Path

from hopper_sim.launch.workers import worker_pool


@contextlib.contextmanager
def executor(jobs: int = 2, scheduler: str | None = None):
    """Where the tasks run: ``jobs`` local worker processes, or the Dask cluster at the
    ``scheduler`` address (its executor gives the same futures; nothing is shared but the
    tasks' arguments and results)."""
    if scheduler:
        from distributed import Client

        with Client(scheduler) as client, client.get_executor(pure=False) as pool:
            yield pool
    else:
        with worker_pool(jobs) as pool:
            yield pool


class TrialStore:
    """Every finished task of a search, one JSON line each (``trials.jsonl``), keyed
    (candidate id, kind, sigma, seed): what ``--resume`` never runs again."""

    def __init__(self, path: Path):
        self.path, self.rows = path, {}
        if path.exists():
            text = path.read_text()
            if text and not text.endswith("\n"):  # cut by a kill: the next line starts afresh
                with open(path, "a") as f:
                    f.write("\n")
            for line in text.splitlines():
                try:
                    r = json.loads(line)
                except json.JSONDecodeError:  # a line cut by a kill: run it again
                    continue
                self.rows[self.key(r)] = r

    @staticmethod
    def key(r: dict) -> tuple:
        return (r["cid"], r["kind"], r.get("sigma"), r.get("seed"))

    def put(self, r: dict) -> None:
        self.rows[self.key(r)] = r
        with open(self.path, "a") as f:
            f.write(json.dumps(r) + "\n")


def _safe(fn, *args):
    try:
        return fn(*args)
    except RuntimeError as e:  # the body cannot stand (settle) or the ASM failed
        return {"error": str(e)}


def run_tasks(pool, tasks: dict[tuple, tuple], store: TrialStore, progress=None) -> None:
    """Run every task ``key -> (fn, args)`` not in ``store`` yet on ``pool``, storing each
    result (with its key's fields) as it ends; ``progress(kind)`` after each."""
    futs = {}
    for key, (fn, args) in tasks.items():
        if key not in store.rows:
            futs[pool.submit(_safe, fn, *args)] = key
    while futs:
        done, _ = wait(futs, return_when=FIRST_COMPLETED)
        for fut in done:
            cid, kind, sigma, seed = futs.pop(fut)
            store.put({"cid": cid, "kind": kind, "sigma": sigma, "seed": seed, **fut.result()})
            if progress:
                progress(kind)
