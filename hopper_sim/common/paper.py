"""The paper's Sec. 4 setting (Nurzaman et al., Entropy 2014): one home for the numbers
the experiments, the analysis and the benchmarks repeat. The nodes' own defaults are
their YAMLs' (``sim_node.yaml``'s ``duration_s``, ``goal_x_m``, ``goal_y_m``); a unit
test holds those to these."""

from __future__ import annotations

TRIAL_DURATION_S = 250.0  # Sec. 4.1: the simulation time of a trial (s)
GOAL_XY_M = (1.0, 1.0)  # Sec. 4.1: the goal at (x, y) = (1, 1) m
PAPER_SIGMAS = (50.0, 100.0, 150.0, 200.0)  # Sec. 4.2: the noise levels (rad/s^2) of Figs. 8-10
# "Within" the goal (m) in the comparison of two activities (Sec. 5's question, the
# project's reach: the paper states no such radius)
NEAR_M = 0.3
