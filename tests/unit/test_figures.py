"""Fig. 8's figure, kept across a process's trials (``figures.fig_trial``), draws what a
new figure draws."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from hopper_sim.analysis import figures
from hopper_sim.analysis.trials import Trial
from hopper_sim.recording.bag_reader import ReadReport


def a_trial(name: str, turn: float, sigma: float, attractors: list[float]) -> Trial:
    """A trial of 250 s: omega wandering between its attractors, a path curling by
    ``turn`` rad over the trial."""
    trial = Trial(Path(name), ReadReport(), {"sigma": str(sigma)})
    t = np.linspace(0.0, 250.0, 5001)
    trial.t_w, trial.omega = list(t), list(35.0 + 10.0 * np.sin(t / (7.0 + turn)))
    trial.attractors = attractors
    heading = turn * t / 250.0
    trial.t_pose, trial.heading = list(t), list(heading)
    trial.xy = [
        (0.004 * s * math.cos(h), 0.004 * s * math.sin(h)) for s, h in zip(t, heading, strict=True)
    ]
    trial.goal = (1.0, 1.0)
    return trial


def pixels(path: Path) -> np.ndarray:
    import matplotlib.image

    return matplotlib.image.imread(path)


def test_a_kept_figure_draws_what_a_new_one_draws(tmp_path):
    first = a_trial("first", 3.0, 50.0, [27.5, 42.5])
    second = a_trial("second", -1.0, 200.0, [20.0, 30.0, 45.0])
    figures._TRIAL_FIGURE.clear()
    figures.fig_trial(second, tmp_path / "new.png")  # on a new figure
    figures._TRIAL_FIGURE.clear()
    figures.fig_trial(first, tmp_path / "first.png")
    kept = figures._TRIAL_FIGURE[0]
    figures.fig_trial(second, tmp_path / "kept.png")  # on the first trial's figure
    assert figures._TRIAL_FIGURE[0] is kept
    new, again = pixels(tmp_path / "new.png"), pixels(tmp_path / "kept.png")
    assert new.shape == again.shape and np.array_equal(new, again)
    assert not np.array_equal(new, pixels(tmp_path / "first.png"))  # a different trial


def test_threads_drawing_at_once_each_get_their_trials_figure(tmp_path):
    """A campaign's threads (a process a trial) draw their Fig. 8s at the same time: each
    file is its trial's, as drawn alone."""
    from concurrent.futures import ThreadPoolExecutor

    trials = [a_trial(f"t{k}", 0.5 * k, 50.0 * (k + 1), [27.5, 42.5]) for k in range(4)]
    figures._TRIAL_FIGURE.clear()
    for t in trials:
        figures.fig_trial(t, tmp_path / f"{t.label}_alone.png")
    with ThreadPoolExecutor(4) as pool:
        list(pool.map(lambda t: figures.fig_trial(t, tmp_path / f"{t.label}.png"), trials * 3))
    for t in trials:
        alone, together = (pixels(tmp_path / f"{t.label}{s}.png") for s in ("_alone", ""))
        assert np.array_equal(alone, together), t.label
