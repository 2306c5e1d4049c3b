"""Run the hopper node graph (run_demo.py, hopper-demo): by default one trial of the
paper's setting (the node YAMLs' values, the last line here), ASM controller, one process
per node.

Experiments (each run its own recorded graph on its own ROS domain):
  --experiment characterize --omegas 0:60:2.5 --duration 10 --out DIR    (Sec. 3.2, Figs. 4-6)
  --experiment noise-sweep [--sigmas S1,S2,...] --trials 20 --duration 250 --out DIR
                                                                       (Sec. 4, Figs. 8-10)
  --experiment grid --sigmas 100,150 --grid k=0.5,1,2 [--grid NAME=...] --trials 5 --out DIR
                                           (the sweep at every ASM setting; the best one)
add --jobs N (graphs at a time, default: cores) or --dask-scheduler ADDRESS.
--attractors auto places the ASM attractors from a characterization.csv (--characterization).
--activity bearing makes A(t) the goal's bearing from the heading (Sec. 5's future work).
--streams lean publishes only what the analysis needs (no viewer topics; bags ~8x smaller).
--composition composed runs a trial's nodes in one process (the same messages, 1.4-2.3x
faster; the default of the experiments), processes one process per node (of a trial)."""

from __future__ import annotations

import argparse
import inspect
import os
from pathlib import Path

from hopper_asm.activity import Activity
from hopper_sim.common import contract
from hopper_sim.common.cli import (
    OneLineParser,
    finite_float,
    float_list,
    grid_entry,
    int_in,
    number_grid,
    yaml_default,
)
from hopper_sim.common.contract import Composition
from hopper_sim.common.paper import PAPER_SIGMAS as SIGMAS
from hopper_sim.common.param_spec import values
from hopper_sim.launch.experiments import CHOICES, EXPERIMENTS, TRIAL
from hopper_sim.launch.graph import USER_DOMAIN_IDS, Discovery
from hopper_sim.launch.overrides import ROLES, Streams

REPO = contract.REPO_ROOT
PROG = "hopper-demo"  # as installed (pyproject.toml's scripts); run_demo.py runs the same


def parse_args(argv=None) -> argparse.Namespace:
    ap = OneLineParser(prog=PROG, description=__doc__ + "\n" + defaults_line())
    add_trial_options(ap)
    add_parameter_options(ap)
    add_network_options(ap)
    add_recording_options(ap)
    add_viewing_options(ap)
    add_experiment_options(ap)
    args = ap.parse_args(argv)
    args.streams = Streams(args.streams)
    default = Composition.PROCESSES if args.experiment == TRIAL else Composition.COMPOSED
    args.composition = Composition(args.composition) if args.composition else default
    check_args(ap, args)
    return args


def defaults_line() -> str:
    """The trial the defaults run, from the node YAMLs (so the help cannot disagree)."""
    from hopper_sim.launch.trial_runner import node_params

    sim, asm = node_params("sim"), node_params("asm")
    return (
        f"defaults: goal ({sim['goal_x_m']:g}, {sim['goal_y_m']:g}), sigma = {asm['sigma']:g}, "
        f"{sim['duration_s']:g} s sim time, {sim['mode']} (sim_node.yaml, asm_node.yaml)"
    )


def _group(ap: argparse.ArgumentParser, title: str, adder) -> argparse._ArgumentGroup:
    """The option group ``title``, described by its adder's docstring."""
    return ap.add_argument_group(title, inspect.cleandoc(adder.__doc__))


def _from_yaml(g, flag: str, kind, what: str, role: str, key: str) -> None:
    """``flag`` overriding ``role``'s YAML ``key``; the help shows the YAML's default."""
    g.add_argument(flag, type=kind, help=f"{what} (default: {yaml_default(role, key)})")


def add_trial_options(ap: argparse.ArgumentParser) -> None:
    """What one trial runs: the controller, its noise, the goal, the clock."""
    g = _group(ap, "trial", add_trial_options)
    _from_yaml(g, "--sigma", finite_float, "ASM noise std", "asm", "sigma")
    _from_yaml(g, "--duration", finite_float, "sim seconds", "sim", "duration_s")
    _from_yaml(g, "--seed", int, "ASM noise seed", "asm", "seed")
    g.add_argument(
        "--activity",
        choices=values(Activity),
        help="ASM activity A(t): k_over_d (Eq. 14), progress (approach speed), bearing "
        "(the goal's bearing, Sec. 5), constant (the control: A held, no sensing; "
        f"docs/guidance.md) (default: {yaml_default('asm', 'activity')})",
    )
    g.add_argument(
        "--goal",
        type=finite_float,
        nargs=2,
        metavar=("X", "Y"),
        help=f"goal (m) (default: x {yaml_default('sim', 'goal_x_m')}, "
        f"y {yaml_default('sim', 'goal_y_m')})",
    )
    g.add_argument(
        "--controller",
        choices=("asm", "constant", "none"),
        help="the controller node the graph starts; none: the simulator waits for yours "
        "(see --discovery) (default: asm, or the one controller the --params files set)",
    )
    _from_yaml(g, "--omega", finite_float, "rad/s for --controller constant", "constant",
               "omega_rad_s")  # fmt: skip
    g.add_argument("--realtime", action="store_true", help="pace the simulator by the wall clock")
    _from_yaml(g, "--rtf", finite_float, "real-time factor for --realtime", "sim",
               "real_time_factor")  # fmt: skip
    g.add_argument(
        "--attractors",
        metavar="auto|A,B,...",
        help="ASM attractors (rad/s), or 'auto': one per behavioural band of --characterization",
    )
    g.add_argument(
        "--characterization",
        type=Path,
        default=REPO / "results" / "characterize" / "characterization.csv",
        help="characterization.csv for --attractors auto (default: the committed one)",
    )
    g.add_argument(
        "--composition",
        choices=[c.value for c in Composition],
        help="processes: one process per node (default for a trial); composed: the trial's "
        "nodes in one process with intra-process delivery, the same messages "
        "(default for --experiment; not with --controller none or --foxglove)",
    )
    g.add_argument("--quiet", action="store_true", help="no progress line")


def add_parameter_options(ap: argparse.ArgumentParser) -> None:
    """Node parameters from files and the command line, merged in this order: --params
    files, --ros-args --params-file files, -p values, --ros-args -p values, then the
    options above (a later value wins). A run's own params/*.yaml reruns it exactly."""
    g = _group(ap, "parameters", add_parameter_options)
    g.add_argument(
        "--params",
        type=Path,
        nargs="+",
        action="extend",
        default=[],
        metavar="FILE",
        help="YAML parameter files, in order: ROS 2's form (node names with ros__parameters, "
        "/** for every node: what a run writes into its params/) or {sim: {...}, asm: {...}} "
        "(default: none)",
    )
    g.add_argument(
        "-p",
        "--param",
        dest="set",
        action="append",
        default=[],
        metavar="ROLE.NAME=VALUE",
        help=f"one parameter of one node (roles: {', '.join(ROLES)}), e.g. -p sim.duration_s=5; "
        "the value is YAML (default: none)",
    )
    g.add_argument(
        "--ros-args",
        nargs=argparse.REMAINDER,
        default=[],
        metavar="ARG",
        help="ROS's own arguments, the last on the line: -p [NODE:]NAME:=VALUE (no NODE: "
        "every node with that parameter) and --params-file FILE (default: none)",
    )


def add_network_options(ap: argparse.ArgumentParser) -> None:
    """Where the graph can be reached: a controller on another machine
    (docs/contract.md, "A controller on another machine")."""
    g = _group(ap, "network", add_network_options)
    g.add_argument(
        "--domain-id",
        type=int_in(USER_DOMAIN_IDS.start, USER_DOMAIN_IDS.stop - 1),
        help="the graph's ROS_DOMAIN_ID (0-232; 0-101 keep clear of Linux's ephemeral ports) "
        "(default: the shell's ROS_DOMAIN_ID when set, else a free one of 1-100 leased for "
        "this run)",
    )
    g.add_argument(
        "--discovery",
        type=Discovery,
        choices=list(Discovery),
        default=Discovery.LOCALHOST,
        help="localhost: this machine only; subnet: multicast on the local network and "
        "ROS_STATIC_PEERS (kept from the shell), for a controller on another machine",
    )


def add_recording_options(ap: argparse.ArgumentParser) -> None:
    """Where the trial is recorded, and what."""
    g = _group(ap, "recording", add_recording_options)
    g.add_argument(
        "--bag",
        type=Path,
        help="run directory (default: ./bags/trial_<date>_<time> in the current directory)",
    )
    g.add_argument("--no-record", action="store_true", help="start no recorder")
    g.add_argument(
        "--record-all",
        action="store_true",
        help="record every topic on the domain, not only the graph's own",
    )
    g.add_argument(
        "--streams",
        choices=[s.value for s in Streams],
        default=Streams.FULL.value,
        help="full: every topic of the contract; lean: no viewer topics, the tip once per "
        "control period (config/streams_lean.yaml: bags ~8x smaller, the graph ~15 %% faster)",
    )


def add_viewing_options(ap: argparse.ArgumentParser) -> None:
    """Watching the trial live (Foxglove) or afterwards (its video)."""
    g = _group(ap, "viewing", add_viewing_options)
    g.add_argument(
        "--foxglove",
        type=int,
        nargs="?",
        const=-1,
        metavar="PORT",
        help="watch live: a Foxglove WebSocket server "
        f"(default port: {yaml_default('foxglove', 'port')})",
    )
    g.add_argument(
        "--foxglove-host",
        metavar="HOST",
        help="address the Foxglove server listens on "
        f"(default {yaml_default('foxglove', 'host')}: this machine only)",
    )
    g.add_argument(
        "--video",
        nargs="?",
        type=Path,
        const=Path("trial.mp4"),
        metavar="FILE",
        help="render the trial's video from its bag afterwards (default <run dir>/trial.mp4)",
    )


def add_experiment_options(ap: argparse.ArgumentParser) -> None:
    """Campaigns of trials: which experiment, its values, where it runs."""
    g = _group(ap, "experiments", add_experiment_options)
    g.add_argument(
        "--experiment",
        choices=CHOICES,
        default=TRIAL,
        help="one trial, or a campaign of them (see above)",
    )
    g.add_argument(
        "--grid",
        type=grid_entry,
        action="append",
        default=[],
        metavar="NAME=V1,V2",
        help="grid: an ASM parameter and its values (repeat for more parameters)",
    )
    g.add_argument(
        "--omegas",
        type=number_grid(),
        default="0:60:2.5",
        help="characterize: a:b:step or a,b,...",
    )
    g.add_argument(
        "--sigmas",
        type=float_list,
        default=",".join(f"{s:g}" for s in SIGMAS),
        help="noise-sweep: comma list (default: the paper's)",
    )
    g.add_argument("--trials", type=int_in(1), default=20, help="noise-sweep: trials per sigma")
    g.add_argument(
        "--control",
        action="store_true",
        help="noise-sweep, grid: each trial's control beside it, the same ASM and noise with "
        "A held at k/d0 (no sensing); advantage.csv: the feedback's advantage (docs/guidance.md)",
    )
    g.add_argument(
        "--jobs",
        type=int_in(1),
        default=os.cpu_count() or 1,
        help="graphs at a time (default: this machine's cores, %(default)s)",
    )
    g.add_argument("--dask-scheduler", metavar="ADDRESS", help="run trials on a Dask cluster")
    g.add_argument(
        "--out", type=Path, help="the experiment's output directory (needed by every experiment)"
    )


def check_args(ap: argparse.ArgumentParser, args: argparse.Namespace) -> None:
    """The combinations of options that cannot work: one line (``ap.error``, exit 2)."""
    if args.experiment != TRIAL and args.out is None:
        ap.error(f"--experiment {args.experiment} needs --out DIR")
    args.grid = dict(args.grid)
    known = grid_names()
    unknown = [n for n in args.grid if n not in known]
    if unknown:
        ap.error(
            f"--grid {unknown[0]}: not a numeric ASM parameter (sigma has --sigmas; "
            f"known: {', '.join(known)})"
        )
    if args.control and (args.experiment == TRIAL or not EXPERIMENTS[args.experiment].controllable):
        ap.error("--control runs a campaign's controls: with --experiment noise-sweep or grid")
    if args.experiment != TRIAL and EXPERIMENTS[args.experiment].needs_grid and not args.grid:
        ap.error(f"--experiment {args.experiment} needs at least one --grid NAME=V1,V2")
    if args.experiment != TRIAL and (
        args.domain_id is not None or args.discovery is not Discovery.LOCALHOST
    ):
        ap.error("--domain-id and --discovery are one trial's: a campaign leases its domains")
    if args.experiment != TRIAL and (args.foxglove is not None or args.video):
        ap.error("--foxglove and --video watch one trial: not with --experiment")
    if args.foxglove is not None and not -1 <= args.foxglove <= 65535:
        ap.error(f"--foxglove {args.foxglove}: a port is 0..65535")
    if args.foxglove_host and args.foxglove is None:
        ap.error("--foxglove-host needs --foxglove")
    if args.video and args.no_record:
        ap.error("--video renders the trial's bag: not with --no-record")
    if args.streams is Streams.LEAN and (args.foxglove is not None or args.video):
        ap.error("--streams lean publishes no frames or markers: not with --foxglove or --video")
    if (
        args.streams is Streams.LEAN
        and args.experiment != TRIAL
        and not EXPERIMENTS[args.experiment].lean
    ):
        ap.error("--streams lean samples the tip at the control rate; Fig. 4 needs it at 100 Hz")


def grid_names() -> list[str]:
    """The ASM parameters a --grid may vary: the numeric ones but sigma (--sigmas) and
    the seed."""
    from hopper_asm.asm_params import ASM_SPECS

    return sorted(s.name for s in ASM_SPECS if s.kind is float and s.name not in ("sigma", "seed"))
