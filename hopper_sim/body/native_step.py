"""The native physics step: the hopper's per-step forces as a PyBullet plugin (no rclpy).

``HopperPhysics`` computes, before every physics step, the ground contact of Eqs. 2-7 and
the beam's spring torques. In Python that is ~8 PyBullet calls and the arithmetic of four
contact points, about two thirds of a step's time. The plugin
(``native/hopper_step_plugin.cpp``) does the same inside PyBullet's own step, from PyBullet's
pre-tick callback, with the same operations in the same order: the trajectories are
bit-identical to the Python step's (tested), only faster.

Built by ``make setup`` (``python -m hopper_sim.body.native_step_cli build``, ``build``
here) against the installed pybullet: its plugin headers come from pybullet's own source
distribution on PyPI (the same version), the library links against the installed pybullet
module. Nothing of PyBullet is vendored in this repository.
"""

from __future__ import annotations

import enum
import os
import struct
import subprocess
import sys
import tarfile
import tempfile
from importlib import metadata
from pathlib import Path

from hopper_sim.common.native_lib import venv_library

SOURCE = Path(__file__).with_name("native") / "hopper_step_plugin.cpp"
# PyBullet looks up initPlugin<postfix>, preTickPluginCallback<postfix>, ...
POSTFIX = "_hopper_step"
# The plugin API's headers inside pybullet's source distribution.
_HEADER_DIR = "examples/SharedMemory/"
HEADERS = (
    "PhysicsClientC_API.h",
    "SharedMemoryPublic.h",
    "PhysicsClientSharedMemory_C_API.h",
    "PhysicsClientSharedMemory2_C_API.h",
    "PhysicsDirectC_API.h",
    "PhysicsClientUDP_C_API.h",
    "PhysicsClientTCP_C_API.h",
    "plugins/b3PluginContext.h",
    "plugins/b3PluginAPI.h",
)
# No fused multiply-adds: the plugin must round exactly as Python does.
CXXFLAGS = ("-O2", "-std=c++17", "-fPIC", "-shared", "-ffp-contract=off", "-Wall", "-Wextra")

PLUGIN_ENV = "HOPPER_STEP_PLUGIN"
COMPILER = ("CXX", "c++")  # the environment variable naming it, and the default
_CONFIGURE, _ENABLE, _TICKS = 1, 2, 3


class PhysicsStep(enum.Enum):
    """Where a physics step's forces are computed (sim_node.yaml ``physics_step``)."""

    NATIVE = "native"  # the plugin, inside stepSimulation (the default)
    PYTHON = "python"  # HopperPhysics.step in Python: the reference, bit-identical


class NativeStepUnavailable(RuntimeError):
    pass


def library_path() -> Path:
    """Where ``build`` puts the plugin: inside the venv (it links against its pybullet);
    ``HOPPER_STEP_PLUGIN`` names another one."""
    return venv_library("hopper_step_plugin.so", PLUGIN_ENV)


def _pybullet_version() -> str:
    return metadata.version("pybullet")


def _fetch_headers(work: Path) -> Path:
    """The plugin headers of the installed pybullet's version, from its sdist on PyPI."""
    version = _pybullet_version()
    sdist_dir = work / "sdist"
    sdist = sdist_dir / f"pybullet-{version}.tar.gz"
    if not sdist.exists():
        subprocess.run(
            [sys.executable, "-m", "pip", "download", "-q", "--no-deps", "--no-binary",
             ":all:", f"pybullet=={version}", "-d", str(sdist_dir)],
            check=True,
        )  # fmt: skip
    include = work / f"include-{version}"
    root = f"pybullet-{version}/{_HEADER_DIR}"
    with tarfile.open(sdist) as tar:
        for name in HEADERS:
            member = tar.getmember(root + name)
            target = include / name
            target.parent.mkdir(parents=True, exist_ok=True)
            target.write_bytes(tar.extractfile(member).read())
    return include


def build(work: Path, force: bool = False) -> Path:
    """Compile the plugin into ``library_path()``; ``work`` (dir) keeps the sdist."""
    out = library_path()
    if out.exists() and not force and out.stat().st_mtime >= SOURCE.stat().st_mtime:
        return out
    include = _fetch_headers(work)
    cxx = os.environ.get(*COMPILER)
    out.parent.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(dir=out.parent) as tmp:
        lib = Path(tmp) / out.name
        # Linked against the pybullet module already loaded by the process that loads the
        # plugin: its C API is the one that serves the calls (same path, same object).
        import pybullet  # here, not at the top: the node's parameters import PhysicsStep

        cmd = [cxx, *CXXFLAGS, f"-I{include}", str(SOURCE), pybullet.__file__, "-o", str(lib)]
        subprocess.run(cmd, check=True)
        os.replace(lib, out)
    return out


def _double_bits(values: list[float]) -> list[int]:
    """Each double as two 32-bit ints: PyBullet passes plugin floats as 32-bit floats."""
    return list(struct.unpack(f"<{2 * len(values)}i", struct.pack(f"<{len(values)}d", *values)))


class NativeStep:
    """The plugin attached to one PyBullet client and body, computing its forces.

    ``q_u_index``: (q index, u index) of each spring joint in PyBullet's state vectors;
    ``stiffness`` (N m/rad) per spring, ``damping`` (N m s/rad); ``ground``: k_x, k_y, k_z
    (N/m), d_x, d_y, d_z (N s/m) of Table 2; ``points``: G1..G4 relative to the foot's
    centre of mass (m).
    """

    def __init__(self, cid: int, body: int, q_u_index, stiffness, damping, ground, points):
        path = library_path()
        if not path.exists():
            raise NativeStepUnavailable(
                f"the native physics step is not built ({path}): run 'make setup', "
                "or set the sim node's physics_step to python"
            )
        import pybullet as pb

        self.pb, self.cid = pb, cid
        self.plugin = pb.loadPlugin(str(path), POSTFIX, physicsClientId=cid)
        if self.plugin < 0:
            raise NativeStepUnavailable(f"PyBullet could not load {path}")
        ints = [_CONFIGURE, body, len(q_u_index)] + [i for qu in q_u_index for i in qu]
        doubles = [*stiffness, damping, *ground] + [v for p in points for v in p]
        self._command(ints + _double_bits(doubles))
        self._command([_ENABLE, 1])

    def _command(self, ints: list[int]) -> int:
        rc = self.pb.executePluginCommand(self.plugin, "", ints, [], physicsClientId=self.cid)
        if rc < 0:
            raise RuntimeError(f"native step: command {ints[0]} refused ({rc})")
        return rc

    def steps_applied(self) -> int:
        """Physics steps the plugin has applied forces to (modulo 2^31)."""
        return self._command([_TICKS])
