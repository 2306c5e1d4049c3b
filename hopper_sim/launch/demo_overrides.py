"""The node parameters a run_demo.py command line asks for (hopper-demo): its --params and
--ros-args files, its -p values, then its options (``demo_options``), merged in that order
into one override dict per role (a later value wins)."""

from __future__ import annotations

from pathlib import Path

from hopper_sim.common import contract
from hopper_sim.common.param_spec import ParameterError
from hopper_sim.launch.overrides import LEAN_STREAMS, ROLES, Streams, read_overrides, set_values


def resolve_attractors(args) -> list[float] | None:
    """--attractors as rad/s values; 'auto' places them from the characterization."""
    if args.attractors is None:
        return None
    if args.attractors != "auto":
        try:
            return [float(x) for x in args.attractors.split(",")]
        except ValueError:
            raise ParameterError(f"--attractors {args.attractors}: 'auto' or numbers") from None
    from hopper_asm.attractor_placement import PlacementError, auto_attractors

    try:
        attractors, found = auto_attractors(args.characterization)
    except PlacementError as e:
        raise ParameterError(f"--attractors auto: {e}") from None
    print(
        f"hopper: attractors {attractors} rad/s from {args.characterization}: "
        + ", ".join(b.describe() for b in found),
        flush=True,
    )
    return attractors


def ros_args(items: list[str]) -> tuple[list[Path], list[str]]:
    """``--ros-args``' parameter files and ``-p`` values (ParameterError for the rest:
    remappings and the like have no node of this graph to go to)."""
    files, values, it = [], [], iter(items)
    for arg in it:
        if arg in ("--ros-args", "--"):
            continue
        if arg not in ("-p", "--param", "--params-file"):
            raise ParameterError(
                f"--ros-args {arg}: only -p NAME:=VALUE and --params-file FILE are taken"
            )
        value = next(it, None)
        if value is None:
            raise ParameterError(f"--ros-args {arg}: needs a value")
        (files if arg == "--params-file" else values).append(value)
    return [Path(f) for f in files], values


def file_overrides(args) -> dict[str, dict]:
    """The overrides of the --params and --ros-args --params-file files and the -p
    values, in that order; resolves ``args.controller`` when it was not given."""
    o: dict[str, dict] = {role: {} for role in ROLES}
    if args.streams is Streams.LEAN:
        read_overrides(LEAN_STREAMS, o, "--streams lean")
    files, ros_values = ros_args(args.ros_args)
    for path in args.params:
        read_overrides(path, o)
    for path in files:
        read_overrides(path, o, "--ros-args --params-file")
    set_values(o, args.set)
    set_values(o, ros_values)
    if args.controller is None:  # the one controller the files set, as a rerun needs
        named = [r for r in contract.CONTROLLER_ROLES if o[r]]
        args.controller = named[0] if len(named) == 1 else "asm"
    return o


def overrides_from(args) -> dict[str, dict]:
    o = file_overrides(args)
    if args.sigma is not None:
        o["asm"]["sigma"] = args.sigma
    if args.seed is not None:
        o["asm"]["seed"] = args.seed
    if args.activity is not None:
        o["asm"]["activity"] = args.activity
    if args.duration is not None:
        o["sim"]["duration_s"] = args.duration
    if args.goal:
        o["sim"]["goal_x_m"], o["sim"]["goal_y_m"] = args.goal
    if args.omega is not None:
        o["constant"]["omega_rad_s"] = args.omega
    if args.controller == "none":
        # An outside controller may take a person a while to start.
        o["sim"].setdefault("startup_timeout_s", 3600.0)
    if args.record_all:
        o["recorder"]["record_all"] = True
    if args.realtime:
        o["sim"]["mode"] = contract.Mode.REALTIME.value
    if args.rtf is not None:
        o["sim"]["real_time_factor"] = args.rtf
    if args.foxglove not in (None, -1):  # -1: --foxglove without a port
        o["foxglove"]["port"] = args.foxglove
    if args.foxglove_host:
        o["foxglove"]["host"] = args.foxglove_host
    attractors = resolve_attractors(args)
    if attractors is not None:
        o["asm"]["attractors_rad_s"] = attractors
    return o
