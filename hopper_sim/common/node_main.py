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
from rclpy.signals import SignalHandlerOptions

from hopper_sim.common.node_params import ParameterExit

EXIT_GRAPH_INCOMPLETE = 3


def run_node(
    name: str, make: Callable, run: Callable, close: Callable, signal_handlers: bool = True
) -> int:
    """``signal_handlers=False``: the node handles SIGINT/SIGTERM itself (the recorder
    drains its subscriptions first); rclpy's handlers would shut the context down.
    Nodes spin rclpy's default executor: the EventsExecutor cost ~4x less CPU per message
    here, but its ``spin()`` did not return on shutdown and its ``spin_once`` hung a
    lockstep simulator in 1 of ~50 cold starts (docs/performance.md)."""
    options = SignalHandlerOptions.ALL if signal_handlers else SignalHandlerOptions.NO
    rclpy.init(args=sys.argv, signal_handler_options=options)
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
