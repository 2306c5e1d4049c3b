"""The campaign's side of its composed workers (``launch.composed_worker``; no rclpy).

Each worker is one process of a ``Graph`` of its own: it holds that graph's domain lease
and liveness pipe (it stops itself when the campaign dies, however it dies), and is
stopped by pid, SIGINT first (its running trial closes its bag), like any node. A
campaign thread keeps its worker from one trial to the next (``WorkerSlots``); one that
died is replaced at the thread's next trial, and every worker started is stopped when
the campaign ends (``WorkerSlots.stop``).
"""

from __future__ import annotations

import contextlib
import json
import os
import select
import threading
import time
from collections.abc import Callable
from pathlib import Path

from hopper_sim.launch.graph import Graph, wait_until
from hopper_sim.launch.trial_runner import RECORDER_STOP_S

WORKER_MODULE = "hopper_sim.launch.composed_worker"
WORKER_LOGS = ".workers"  # in the campaign's output directory: the workers' own logs
START_TIMEOUT_S = 180.0  # a worker's imports, on a loaded machine
# Its running trial's bag is closed before it exits: a recorder's time to drain and close
STOP_TIMEOUT_S = RECORDER_STOP_S
EOF_WAIT_S = 5.0  # an idle worker told EOF: its exit, before it is signalled
POLL_S = 0.2


class WorkerGone(Exception):
    """The worker process ended (its exit code in ``code``) or stopped answering."""

    def __init__(self, code: int | None, what: str):
        super().__init__(what)
        self.code = code


class ComposedWorker:
    """One worker process: started here, asked to run trials, stopped by pid."""

    def __init__(self, log_dir: Path, name: str, poll: Callable[[], None] | None = None):
        t0 = time.monotonic()
        self.name = name
        self.graph = Graph(log_dir)
        self.node = self.graph.start_module(name, WORKER_MODULE, pipes=True)
        self._buf = b""
        self._busy = True  # starting
        try:
            self.pid = self._reply(poll, START_TIMEOUT_S)["pid"]
        except BaseException:
            self.stop()
            raise
        self.start_s = time.monotonic() - t0  # its interpreter and imports
        self._busy = False
        self.trials = 0

    @property
    def alive(self) -> bool:
        return self.node.returncode() is None

    def log_tail(self, lines: int = 10) -> str:
        return self.node.log_tail(lines)

    def run(
        self, request: dict, poll: Callable[[], None] | None = None, deadline_s: float | None = None
    ) -> dict:
        """Send a trial's request and wait for its reply, at most ``deadline_s`` s (None:
        no limit; past it WorkerGone, and the caller stops the worker); ``poll()`` is
        called a few times a second meanwhile (it raises to stop waiting: the caller then
        stops the worker)."""
        if poll is not None:
            poll()  # not a trial started only to be stopped
        try:
            self.node.popen.stdin.write(json.dumps(request).encode() + b"\n")
            self.node.popen.stdin.flush()
        except (BrokenPipeError, ValueError):  # ValueError: its stdin closed
            raise WorkerGone(self.node.popen.poll(), f"{self.name} is gone") from None
        self.trials += 1
        self._busy = True  # until its reply: a stop then ends its trial by signal
        reply = self._reply(poll, deadline_s, "gave no reply")
        self._busy = False
        return reply

    def _reply(
        self, poll: Callable[[], None] | None, timeout_s: float | None, late: str = "did not start"
    ) -> dict:
        """The next line the worker writes, as JSON (WorkerGone: it ``late`` within
        ``timeout_s``)."""
        fd = self.node.popen.stdout.fileno()
        deadline = None if timeout_s is None else time.monotonic() + timeout_s
        while b"\n" not in self._buf:
            if poll is not None:
                poll()
            if select.select([fd], [], [], POLL_S)[0]:
                chunk = os.read(fd, 65536)
                if not chunk:  # its end of the pipe closed: it exited
                    code = self.node.popen.wait(STOP_TIMEOUT_S)
                    raise WorkerGone(code, f"{self.name} exited with {code}")
                self._buf += chunk
            elif deadline is not None and time.monotonic() > deadline:
                raise WorkerGone(None, f"{self.name} {late} within {timeout_s:g} s")
        line, _, self._buf = self._buf.partition(b"\n")
        return json.loads(line)

    def close_input(self) -> None:
        """EOF on its stdin: an idle worker ends at once (closing its trial's context,
        its interpreter: ~0.5 s, which workers told together spend together)."""
        with contextlib.suppress(OSError, ValueError):
            self.node.popen.stdin.close()

    def stop(self) -> int | None:
        """EOF on its stdin, then stopped by pid (SIGINT, SIGTERM, SIGKILL, each after
        its share of ``STOP_TIMEOUT_S``, as a node is): its exit code."""
        self.close_input()
        if not self._busy:  # idle: it is on its way out already
            wait_until(lambda: not self.alive, time.monotonic() + EOF_WAIT_S)
        codes = self.graph.stop(timeouts={self.name: STOP_TIMEOUT_S})
        with contextlib.suppress(OSError, ValueError):
            self.node.popen.stdout.close()
        return codes.get(self.name)


class WorkerSlots:
    """One worker per campaign thread, started at the thread's first trial and kept for
    its next ones."""

    def __init__(self, log_dir: Path):
        self.log_dir = Path(log_dir)
        self._local = threading.local()
        self._lock = threading.Lock()
        self._started: list[ComposedWorker] = []

    def current(self) -> ComposedWorker | None:
        """This thread's worker, if it has a live one (one that died idle is reaped here,
        its domain lease and pipes let go, not at the campaign's end)."""
        worker = getattr(self._local, "worker", None)
        if worker is not None and not worker.alive:
            self.discard(worker)
            return None
        return worker

    def worker(self, poll: Callable[[], None] | None = None) -> ComposedWorker:
        """This thread's worker, started now if it has none (or it died)."""
        worker = self.current()
        if worker is None:
            with self._lock:
                name = f"worker{len(self._started)}"
                self._started.append(None)  # the name is taken
            worker = ComposedWorker(self.log_dir, name, poll)
            with self._lock:
                self._started[int(name.removeprefix("worker"))] = worker
            self._local.worker = worker
        return worker

    def discard(self, worker: ComposedWorker) -> None:
        """Stop ``worker`` (stopped mid-trial, or broken); the thread starts another."""
        worker.stop()
        if getattr(self._local, "worker", None) is worker:
            self._local.worker = None

    def stop(self) -> None:
        """Stop every worker started (by pid; those already gone are reaped)."""
        with self._lock:
            started = [w for w in self._started if w is not None]
        for worker in started:
            worker.close_input()
        for worker in started:
            worker.stop()
