"""Is the goal approach guided? The distance feedback against its own absence (activity
``constant``, the same ASM and noise with A held at the start's k/d), with the goal at
bearings all around the start (docs/guidance.md, ``hopper-guidance``)."""
