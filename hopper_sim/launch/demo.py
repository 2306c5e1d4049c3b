"""Run the hopper node graph (run_demo.py, hopper-demo): one recorded trial
(``demo_trial``), or a campaign of them (``demo_campaign``), as the options of
``launch.demo_options`` say (their table is that module's docstring, printed by --help).
The command line: it parses and calls."""

from __future__ import annotations

import sys

from hopper_sim.launch.demo_campaign import run_experiment
from hopper_sim.launch.demo_options import parse_args
from hopper_sim.launch.demo_trial import run_one_trial
from hopper_sim.launch.experiments import TRIAL


def main(argv=None) -> int:
    args = parse_args(argv)
    return run_one_trial(args) if args.experiment == TRIAL else run_experiment(args)


if __name__ == "__main__":  # python -m hopper_sim.launch.demo: what run_demo.py runs
    sys.exit(main())
