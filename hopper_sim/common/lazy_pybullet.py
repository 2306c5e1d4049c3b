"""pybullet, imported at its first use (no rclpy, nothing of hopper).

Its import prints a build banner on stdout (``pybullet build time: ...``), which no
``--help`` and no one-line usage error should show: the command lines that reach the
physics import this stand-in, and the module loads when a physics call first needs it.
"""

from __future__ import annotations

import importlib
from types import ModuleType


class LazyModule:
    """A module imported at the first attribute asked of it; each attribute is then kept
    on this object, so a later lookup is a plain attribute read (the physics loop calls
    pybullet thousands of times a sim second)."""

    def __init__(self, name: str):
        self._name = name
        self._module: ModuleType | None = None

    def __getattr__(self, attr: str):
        if self._module is None:
            self._module = importlib.import_module(self._name)
        value = getattr(self._module, attr)
        setattr(self, attr, value)
        return value


pb = LazyModule("pybullet")
