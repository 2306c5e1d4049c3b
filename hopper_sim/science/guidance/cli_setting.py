"""The verbs' shared reading of their arguments (``hopper-guidance``, ``cli``)."""

from __future__ import annotations


def setting(args):
    """The config, sigmas and trial numbers the arguments ask, and the setting's
    reading (``science.reading``: its label, body, goal and ASM overrides)."""
    from hopper_sim.science.guidance.config import load_config
    from hopper_sim.science.reading import reading

    cfg = load_config(args.config)
    sigmas = args.sigmas or [float(s) for s in cfg["sigmas"]]
    trials = [int(t) for t in cfg["trials"][args.trials]]
    return cfg, sigmas, trials, reading(args.params)


def progress(every: int = 10, what: str = "tasks"):
    """A counter of ended tasks that prints every ``every`` of them (``what``: their name)."""
    n = [0]

    def tick(_kind):
        n[0] += 1
        if n[0] % every == 0:
            print(f"  {n[0]} {what} done", flush=True)

    return tick
