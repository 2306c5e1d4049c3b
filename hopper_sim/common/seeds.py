"""The noise seed of a trial: one rule for the campaigns (``launch``) and the science that
reruns their trials alone (``science``), so both read it from this layer."""

import numpy as np


def trial_seed(sigma: float, trial: int) -> int:
    """The ASM seed of trial ``trial`` at noise ``sigma``: any trial can be rerun alone."""
    return int(np.random.SeedSequence([round(sigma * 1000), int(trial)]).generate_state(1)[0])
