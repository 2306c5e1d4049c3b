"""The ``main()`` every node shares: init, build, run, and always close and shut down.

A bad parameter (``ParameterExit``) gives its exit code; Ctrl-C and SIGTERM (rclpy turns
both into ``ExternalShutdownException``) give 0 after a clean close; an incomplete graph
at start (``TimeoutError``) gives 3 with one line on stderr.
"""

from __future__ import annotations

import sys
from collections.abc import Callable

import rclpy
from rclpy.executors import ExternalShutdownException

from hopper_sim.node_params import ParameterExit

EXIT_GRAPH_INCOMPLETE = 3
SPIN_TIMEOUT_S = 0.1


def events_executor(node):
    """rclpy's EventsExecutor with ``node``. The default executor rebuilds its wait set
    for every callback: ~0.35 ms of CPU per message in the recorder here (py-spy: 80 % of
    its time went there); the events executor takes them from a queue filled in C++
    (~0.09 ms a message, measured the same way)."""
    from rclpy.experimental import EventsExecutor

    executor = EventsExecutor()
    executor.add_node(node)
    return executor


def spin_events(node) -> None:
    """Spin ``node`` until shutdown. ``EventsExecutor.spin()`` does not return when the
    context shuts down (rclpy 7.1.6, seen here), so this loops on ``spin_once``."""
    executor = events_executor(node)
    try:
        while rclpy.ok():
            executor.spin_once(timeout_sec=SPIN_TIMEOUT_S)
    finally:
        executor.shutdown(timeout_sec=1.0)


def run_node(name: str, make: Callable, run: Callable, close: Callable) -> int:
    rclpy.init(args=sys.argv)
    obj = None
    code = 0
    try:
        obj = make()
        code = run(obj) or 0
    except ParameterExit as e:
        code = e.code
    except (KeyboardInterrupt, ExternalShutdownException):
        code = 0
    except TimeoutError as e:
        print(f"{name}: {e}", file=sys.stderr, flush=True)
        code = EXIT_GRAPH_INCOMPLETE
    finally:
        if obj is not None:
            close(obj)
        rclpy.try_shutdown()
    return code
