#!/usr/bin/env python3
"""Run the hopper node graph: one trial of the paper's setting, or an experiment.

The graph and its options are in ``hopper_sim.launch.demo`` (also installed as the
``hopper-demo`` command); ``run_demo.py --help`` lists them.
"""

import sys

from hopper_sim.launch.demo import main

if __name__ == "__main__":
    sys.exit(main())
