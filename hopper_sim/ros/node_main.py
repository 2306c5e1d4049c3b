"""The ``main()`` every node shares: init, build, run, and always close and shut down.

A bad parameter (``ParameterExit``) gives its exit code; Ctrl-C and SIGTERM (``init``'s
handlers shut the context down: ``ExternalShutdownException``) give 0 after a clean
close; an incomplete graph at start (``TimeoutError``) gives 3 with one line on stderr.
"""

from __future__ import annotations

import os
import signal
import stat
import sys
import threading
from collections.abc import Callable

import rclpy
from rclpy._rclpy_pybind11 import RCLError
from rclpy.exceptions import NotInitializedException
from rclpy.executors import ExternalShutdownException
from rclpy.signals import SignalHandlerOptions

from hopper_sim.common.contract import PARENT_FD_ENV, STOP_SIGNALS, ExitCode
from hopper_sim.ros.node_params import ParameterExit


def stop_with_parent() -> None:
    """If started by a graph, SIGTERM ourselves once the graph's parent is gone: its
    liveness pipe reads EOF when its last writer (the parent) exits, however it exits.
    The signal takes the node's own clean way out (``init``'s handler, the recorder's drain)."""
    fd = os.environ.get(PARENT_FD_ENV)
    if not fd or not fd.isdigit():
        return
    try:  # only a pipe handed down by the graph: the variable alone (a process started
        # with the graph's environment but not by it) names no open pipe
        if not stat.S_ISFIFO(os.fstat(int(fd)).st_mode):
            return
    except OSError:
        return

    def watch(fd: int) -> None:
        try:
            while os.read(fd, 64):
                pass
        except OSError:
            pass
        os.kill(os.getpid(), signal.SIGTERM)

    threading.Thread(target=watch, args=(int(fd),), daemon=True, name="parent-watch").start()


_stop = threading.Event()  # a stop signal came
_started = threading.Event()  # rclpy.init has returned: the context can be shut down


def _shut_down(_signum, _frame) -> None:
    """The stop handler: no rclpy call here. Python runs it in the main thread between two
    bytecodes, possibly inside one of rclpy's locks (``Context.ok()`` holds the context's,
    not re-entrant), where shutting down would wait on that lock for ever; a thread takes
    it once the main thread has let go. Before ``rclpy.init`` has returned, only noted:
    ``init`` shuts down once it has."""
    _stop.set()
    if _started.is_set():
        threading.Thread(target=rclpy.try_shutdown, daemon=True, name="stop").start()


def install_stop_handlers() -> None:
    """SIGINT and SIGTERM note the stop (``stop_requested``) and, once ``init`` has
    started rclpy, shut its context down. For a tool that has work to do before ``init``
    (the replay reads its bag first)."""
    for sig in STOP_SIGNALS:
        signal.signal(sig, _shut_down)


def stop_requested() -> bool:
    """Whether SIGINT or SIGTERM came. Reads the flag alone (no lock): safe in the main
    thread's loops, which the handler interrupts."""
    return _stop.is_set()


def init(args: list[str], stop_handlers: bool = True, domain_id: int | None = None) -> None:
    """``rclpy.init`` with the stop every node shares: SIGINT and SIGTERM shut the context
    down, so the executor's next wait ends with ``ExternalShutdownException``.
    ``stop_handlers=False``: no handlers, the caller installs its own (the recorder drains).
    ``domain_id``: the context's ROS domain (default: ``ROS_DOMAIN_ID``); a process that
    runs one trial after another inits and shuts down once a trial, each on its own.

    Why not rclpy's default: it hands SIGINT on to Python's, whose KeyboardInterrupt is
    raised wherever the main thread is, also inside a pybind11 call of rclpy
    (``take_message``), where it came out as a RuntimeError or TypeError while the context
    still looked alive: exit 1 (seen in the simulator and the composed process). Ours are
    installed first; rclpy's, installed by ``rclpy.init`` after them, chain to them and
    wake every executor's wait, so an idle ``spin`` ends too (probed: in 0.5 s)."""
    if stop_handlers:
        install_stop_handlers()
    options = SignalHandlerOptions.ALL if stop_handlers else SignalHandlerOptions.NO
    rclpy.init(args=args, domain_id=domain_id, signal_handler_options=options)
    _started.set()
    if _stop.is_set():  # a signal while starting: the node is made on a context shut down
        rclpy.try_shutdown()


SPIN_WAIT_S = 0.5  # the longest a node's idle wait lasts before it looks at its context


def spin(node) -> None:
    """``rclpy.spin`` with bounded waits: the executor waits at most SPIN_WAIT_S, then
    checks the context, so a stop whose wake-up is lost still ends the spin within that.
    Why: a controller blocked in rclpy.spin's untimed wait (inside Fast DDS) missed its
    SIGINT's wake-up once and was still running 30 s later; a bounded wait costs an
    idle node two wake-ups a second."""
    executor = rclpy.get_global_executor()
    executor.add_node(node)
    try:
        while executor.context.ok():
            executor.spin_once(timeout_sec=SPIN_WAIT_S)
    finally:
        executor.remove_node(node)


def run_node(
    name: str, make: Callable, run: Callable, close: Callable, signal_handlers: bool = True
) -> int:
    """Make the node, run it, close it: the exit code is ``run``'s, or ``close``'s if it
    returns one. ``signal_handlers=False``: the node handles SIGINT/SIGTERM itself (the recorder
    drains its subscriptions first); ``init``'s would shut the context down.
    Nodes spin rclpy's default executor: the EventsExecutor cost ~4x less CPU per message
    here, but its ``spin()`` did not return on shutdown and its ``spin_once`` hung a
    lockstep simulator in 1 of ~50 cold starts (docs/performance.md)."""
    init(sys.argv, stop_handlers=signal_handlers)
    stop_with_parent()
    made = []

    def body():
        made.append(make())
        return run(made[0])

    code = ExitCode.FAILURE  # an exception raised past exit_code: Python's own code for it
    try:
        code = exit_code(name, body)
    finally:
        # Closing: further signals (the graph's SIGINT after a SIGTERM) are ignored, the
        # stop is under way. Before the stop handlers, one raised KeyboardInterrupt inside
        # close and lost the node's last words (seen: the simulator's exit -2).
        for sig in STOP_SIGNALS:
            signal.signal(sig, signal.SIG_IGN)
        if made:
            code = close(made[0]) or code  # a code from close: what closing found
        rclpy.try_shutdown()
    return code


def exit_code(name: str, body: Callable[[], int | None]) -> int:
    """``body()``'s exit code (None: 0), and the ends every node shares as codes: a bad
    parameter its code, Ctrl-C or SIGTERM 0, an incomplete graph at start 3 with one
    line on stderr naming ``name``."""
    try:
        return body() or ExitCode.OK
    except ParameterExit as e:
        return e.code
    except (KeyboardInterrupt, ExternalShutdownException):
        return ExitCode.OK
    except (RCLError, NotInitializedException):
        if rclpy.ok():
            raise
        # a publish or take racing the context's shutdown by a stop signal, or a node
        # made after a signal that came while rclpy was starting
        return ExitCode.OK
    except TimeoutError as e:
        print(f"{name}: {e}", file=sys.stderr, flush=True)
        return ExitCode.GRAPH_INCOMPLETE
