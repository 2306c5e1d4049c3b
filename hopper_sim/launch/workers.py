"""Local worker processes for the commands that run many simulations (the goal search, the
calibration, the characterization, the steering runs, the bench): a process pool that
stops with its command.

Why not a bare ``ProcessPoolExecutor``: leaving its ``with`` on Ctrl-C waits for every
task already submitted (a goal search's 250 s trials: the search ran on for minutes after
its SIGINT), and a parent killed by a signal leaves its workers running (seen: two
orphaned workers of a SIGTERMed search, each inside a trial). Here:

- leaving the ``with`` on an exception (KeyboardInterrupt included) cancels what has not
  started and terminates the workers by pid;
- each worker dies with its parent (Linux ``PR_SET_PDEATHSIG``: SIGTERM when the parent
  exits, however it exits) and leaves SIGINT to the parent, so a Ctrl-C at the terminal
  prints no traceback per worker.
"""

from __future__ import annotations

import contextlib
import ctypes
import functools
import os
import signal
import sys
from collections.abc import Callable, Iterator
from concurrent.futures import ProcessPoolExecutor

from hopper_sim.common.contract import STOP_SIGNALS, ExitCode

PR_SET_PDEATHSIG = 1  # <linux/prctl.h>
JOIN_S = 5.0  # how long a terminated worker is given to go before SIGKILL (s)


def _worker_start(parent_pid: int) -> None:
    """In each worker, before its first task: SIGTERM when the parent goes, and ends it
    (the default action: a handler the parent had, such as ``interruptible``'s, is
    inherited by the fork and would turn it into a KeyboardInterrupt the worker survives);
    Ctrl-C left to the parent."""
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    with contextlib.suppress(OSError, AttributeError):  # not Linux: no parent-death signal
        ctypes.CDLL(None, use_errno=True).prctl(PR_SET_PDEATHSIG, signal.SIGTERM)
    if os.getppid() != parent_pid:  # the parent went before the signal was asked for
        os._exit(1)


def stop(pool: ProcessPoolExecutor) -> None:
    """Cancel what has not started and end the workers now, by pid (SIGTERM, then SIGKILL
    after JOIN_S)."""
    # Python 3.11 has no public way to end running workers (3.14's terminate_workers)
    procs = list((getattr(pool, "_processes", None) or {}).values())
    pool.shutdown(wait=False, cancel_futures=True)
    for p in procs:
        with contextlib.suppress(OSError):
            p.terminate()
    for p in procs:
        p.join(JOIN_S)
        if p.is_alive():
            p.kill()
            p.join()


@contextlib.contextmanager
def worker_pool(jobs: int) -> Iterator[ProcessPoolExecutor]:
    """``jobs`` worker processes: waited for when the ``with`` ends normally, stopped
    (``stop``) when it ends on an exception."""
    pool = ProcessPoolExecutor(jobs, initializer=_worker_start, initargs=(os.getpid(),))
    try:
        yield pool
    except BaseException:
        stop(pool)
        raise
    pool.shutdown(wait=True)


def _interrupt(_signum, _frame) -> None:
    raise KeyboardInterrupt


def interruptible(prog: str) -> Callable[[Callable[..., int]], Callable[..., int]]:
    """A command line's ``main`` that stops on Ctrl-C and SIGTERM alike: its pool stopped
    (``worker_pool``), one line on stderr, exit 130 (``ExitCode.INTERRUPTED``), what was
    finished kept (each command writes a task's result as it ends)."""

    def wrap(main: Callable[..., int]) -> Callable[..., int]:
        @functools.wraps(main)
        def run(*args, **kwargs) -> int:
            # SIGINT too, explicitly: a command started in the background by a shell
            # without job control (`cmd &`, `nohup`) inherits SIGINT ignored, and Python
            # then installs no handler of its own (seen: a search that ran on after it)
            previous = {sig: signal.signal(sig, _interrupt) for sig in STOP_SIGNALS}
            try:
                return main(*args, **kwargs)
            except KeyboardInterrupt:
                print(f"{prog}: stopped before its work was done", file=sys.stderr, flush=True)
                return ExitCode.INTERRUPTED
            finally:
                for sig, handler in previous.items():
                    signal.signal(sig, handler)

        return run

    return wrap
