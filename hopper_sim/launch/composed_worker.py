"""A campaign's worker: one process that runs composed trials one after another
(``python -m hopper_sim.launch.composed_worker``, started by ``launch.worker_client``).

Why: a composed trial's own process paid, for every trial, the interpreter, the imports
(rclpy, the middleware, PyBullet, the node classes) and the middleware's start before
its first step, and after the campaign its bag was read back for its summary; here the
first is paid once a worker, the second not at all. Each trial still gets a graph of
its own: a fresh rclpy context on a ROS domain
of its own (``DomainLeases``: never the previous trial's), fresh nodes and intra-process
delivery (``composed_trial.run``, the same code as ``hopper-composed``), its parameter files
and its log (``logs/composed.log``) in its run directory; then its bag is checked and
its summary read here from what its recorder wrote (``live_summary``), while the
campaign's other worker runs its trial.

Requests, one JSON line each on stdin: ``{"argv": hopper-composed's arguments,
"run_dir": ..., "figure": Fig. 8's path or null}``. Replies, one JSON line each on the
stdout the worker was started with (first ``{"ready": true, "pid": ...}``): ``{"code":
the trial's exit code (composed's), "stopped": a stop signal ended the trial, "exiting":
one came (the worker ends after this reply), "phases": wall s of each phase,
"domain_id"}`` and, for a finished trial, ``live_summary.summarise``'s. What the code
prints goes to the log, never into the replies. SIGINT and SIGTERM (and the parent's
death, ``stop_with_parent``) end the running trial as they end a composed process, its
bag complete, and then the worker; so does EOF on stdin, between trials.
"""

from __future__ import annotations

import contextlib
import json
import os
import select
import sys
import time
import traceback
from collections.abc import Iterator
from pathlib import Path

import rclpy
from rclpy.utilities import remove_ros_args

from hopper_sim.common import contract
from hopper_sim.common.run_layout import logs_dir
from hopper_sim.launch import composed_trial, live_summary
from hopper_sim.launch.graph import DomainLease, log_path
from hopper_sim.ros.node_main import init, install_stop_handlers, stop_requested, stop_with_parent

PROG = "hopper-composed-worker"
POLL_S = 0.2  # between trials: how often a stop is looked for while waiting for a request


class DomainLeases:
    """A ROS domain for each trial, leased here: the next one before the last one is let
    go, so two trials in a row never share one (nothing of a trial's participant, gone
    with its context, can meet the next trial's)."""

    def __init__(self):
        self.current: DomainLease | None = None

    def next(self) -> int:
        lease = DomainLease()
        self.release()
        self.current = lease
        return lease.domain_id

    def release(self) -> None:
        if self.current is not None:
            self.current.release()
            self.current = None


def requests(fd: int = 0) -> Iterator[dict]:
    """The requests on ``fd``, until EOF or a stop signal."""
    buf = b""
    while not stop_requested():
        if b"\n" in buf:
            line, _, buf = buf.partition(b"\n")
            yield json.loads(line)
            continue
        if not select.select([fd], [], [], POLL_S)[0]:
            continue
        chunk = os.read(fd, 65536)
        if not chunk:
            return
        buf += chunk


@contextlib.contextmanager
def trial_log(path: Path):
    """The process's stderr (and so stdout, the log's) into ``path`` while a trial runs:
    the run directory keeps its trial's log, the native libraries' lines included."""
    path.parent.mkdir(parents=True, exist_ok=True)
    sys.stdout.flush()
    sys.stderr.flush()
    saved = os.dup(2)
    fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_APPEND, 0o644)
    try:
        os.dup2(fd, 2)
        os.dup2(fd, 1)
        yield
    finally:
        sys.stdout.flush()
        sys.stderr.flush()
        os.dup2(saved, 2)
        os.dup2(saved, 1)
        os.close(fd)
        os.close(saved)


def run_trial(argv: list[str], leases: DomainLeases) -> tuple[int, composed_trial.Tap]:
    """One composed trial on a fresh context and domain (``tap.domain_id``): its exit
    code, and what it gave."""
    tap = composed_trial.Tap(keep=live_summary.KEEP)
    try:
        roles = composed_trial.parse_roles(remove_ros_args([PROG, *argv])[1:])
    except SystemExit as e:  # its one line is in the log
        return int(e.code or contract.ExitCode.USAGE), tap
    try:
        tap.domain_id = leases.next()
        init([PROG, *argv], domain_id=tap.domain_id)
        return composed_trial.run(roles, tap), tap
    except Exception:
        traceback.print_exc()
        return contract.ExitCode.FAILURE, tap
    finally:
        rclpy.try_shutdown()  # composed_trial.run's close did, unless init failed


def serve(request: dict, leases: DomainLeases) -> dict:
    """Run a request's trial, check and summarise it: the reply."""
    run_dir = Path(request["run_dir"])
    t0 = time.monotonic()
    with trial_log(log_path(logs_dir(run_dir), contract.COMPOSED_PROCESS)):
        code, tap = run_trial(request["argv"], leases)
        closed = time.monotonic()
        stopped = stop_requested()
        phases = trial_phases(t0, tap, closed)
        reply = {"code": int(code), "stopped": stopped, "phases": phases}
        reply["domain_id"] = tap.domain_id
        if code == contract.ExitCode.OK and not stopped and tap.loop_start is not None:
            figure = request.get("figure")
            try:
                reply |= live_summary.summarise(
                    run_dir, tap.kept, tap.custom, Path(figure) if figure else None, phases
                )
            except Exception:  # the trial stands; the campaign's analysis reads its bag
                traceback.print_exc()
    return reply


def trial_phases(t0: float, tap: composed_trial.Tap, closed: float) -> dict[str, float]:
    """The wall s of a trial's phases: its graph made and matched (context, nodes, the
    recorder subscribed; the settle apart), the settle, the trial loop, its close (the
    final status, the recorder's last batch and its bag's close, the context's end)."""
    if tap.loop_start is None:  # it never ran: all of it was start-up
        return {"startup_s": closed - t0}
    loop_end = tap.loop_start + tap.loop_s
    return {
        "startup_s": tap.loop_start - t0 - tap.settle_s,
        "settle_s": tap.settle_s,
        "trial_loop_s": tap.loop_s,
        "close_s": closed - loop_end,
    }


def main() -> int:
    replies = os.fdopen(os.dup(1), "w", buffering=1)
    os.dup2(2, 1)  # print() goes to the log, never into the replies
    install_stop_handlers()
    stop_with_parent()
    composed_trial.node_classes()  # their imports now, the worker's start (not its first trial's)
    leases = DomainLeases()

    def send(reply: dict) -> None:
        replies.write(json.dumps(reply) + "\n")

    try:
        send({"ready": True, "pid": os.getpid()})
        for request in requests():
            reply = serve(request, leases)
            reply["exiting"] = stop_requested()  # a signal since: its last reply
            send(reply)
            if reply["exiting"]:
                break
    except BrokenPipeError:  # the campaign is gone: nobody to reply to
        pass
    finally:
        leases.release()
    return contract.ExitCode.OK


if __name__ == "__main__":
    sys.exit(main())
