"""``hopper-composed``: one trial's nodes composed into one process (``composed_trial``).

    python -m hopper_sim.launch.composed --nodes sim,asm,recorder --ros-args \\
        --params-file <each node's file> ... -p hopper_asm:use_sim_time:=true ...

The command line: it parses the roles and calls ``composed_trial.run``. Exit codes as
the nodes': 0, 2 a bad parameter, 3 an incomplete graph at start, 4 the trial failed, 5
the bag could not be written. SIGINT / SIGTERM end the trial.
"""

from __future__ import annotations

import sys

from rclpy.utilities import remove_ros_args

from hopper_sim.launch.composed_trial import PROG, parse_roles, run
from hopper_sim.ros.node_main import init, stop_with_parent


def main(argv: list[str] | None = None) -> int:
    """``argv``: the arguments after the program's name (default: the command line's)."""
    argv = sys.argv[1:] if argv is None else list(argv)
    roles = parse_roles(remove_ros_args([PROG, *argv])[1:])
    init([PROG, *argv])  # SIGINT / SIGTERM shut the context down: the trial ends, closes
    stop_with_parent()
    return run(roles)


if __name__ == "__main__":
    sys.exit(main())
