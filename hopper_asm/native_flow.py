"""The ASM's integrator in C (no rclpy): ``asm.midpoint_flow``'s substeps, the same bits.

A control period takes ~60-180 adaptive midpoint substeps of dw/dt = -U'(w) a + eps; in
Python (the generated code of ``asm.midpoint_flow``) ~96 us a period here, the composed
trial's largest cost beside the physics and the recorder; in C (``native/asm_flow.c``,
through ctypes) ~18 us, the same operations in the same order without fused
multiply-adds: the same bits (``tests/unit/test_asm.py``). ``Asm`` uses it
when it is built and the generated Python otherwise.

Built by ``make setup`` (``python -m hopper_asm.native_flow_cli build``, ``build`` here)
with the C compiler (``CC``, default ``cc``) into the venv.
"""

from __future__ import annotations

import ctypes
import os
import subprocess
import tempfile
from collections.abc import Callable
from pathlib import Path

from hopper_sim.common.native_lib import venv_library

SOURCE = Path(__file__).with_name("native") / "asm_flow.c"
CFLAGS = ("-O2", "-fPIC", "-shared", "-ffp-contract=off", "-Wall", "-Wextra")
LIBRARY_ENV = "HOPPER_ASM_FLOW"
COMPILER = ("CC", "cc")  # the environment variable naming it, and the default
_STIFF = 1  # asm_flow.c's return code: the rest of the period relaxes onto the rest point


def library_path() -> Path:
    """Where ``build`` puts the library (the venv); ``HOPPER_ASM_FLOW`` names another."""
    return venv_library("asm_flow.so", LIBRARY_ENV)


def build(force: bool = False) -> Path:
    """Compile ``native/asm_flow.c`` into ``library_path()`` (unless it is newer)."""
    out = library_path()
    if out.exists() and not force and out.stat().st_mtime >= SOURCE.stat().st_mtime:
        return out
    out.parent.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(dir=out.parent) as tmp:
        lib = Path(tmp) / out.name
        cmd = [os.environ.get(*COMPILER), *CFLAGS, str(SOURCE), "-o", str(lib)]
        subprocess.run(cmd, check=True)
        os.replace(lib, out)
    return out


def native_flow(
    du,
    d2u,
    stiff_relax: float,
    step_stiffness: float,
    max_move_rad_s: float,
    max_substeps: int,
) -> Callable[[float, float, float, float], tuple[float, bool]] | None:
    """``integrate(w, a, eps, dt) -> (w, stiff)`` as ``asm.midpoint_flow`` makes it, for the
    potential whose U' and U'' have the coefficients ``du`` and ``d2u`` (lowest power
    first), in C; None where the library is not built. The bounds are ``asm``'s:
    ``stiff_relax`` (stiffness x remaining s), ``step_stiffness`` (h A |U''| of one
    substep), ``max_move_rad_s`` (rad/s a substep), ``max_substeps``."""
    path = library_path()
    try:  # not built, or built for another machine: the generated Python (the same bits)
        fn = ctypes.CDLL(str(path)).hopper_asm_flow
    except (OSError, AttributeError):
        return None
    d = ctypes.c_double
    fn.argtypes = [ctypes.POINTER(d), d, d, d, d, ctypes.POINTER(d)]
    fn.restype = ctypes.c_int
    values = [len(du), len(d2u), stiff_relax, step_stiffness, max_move_rad_s, max_substeps]
    values += [*du, *d2u]
    params = (d * len(values))(*map(float, values))
    out = d()
    ref = ctypes.byref(out)

    def integrate(w: float, a: float, eps: float, dt: float) -> tuple[float, bool]:
        code = fn(params, w, a, eps, dt, ref)
        if code < 0:
            raise RuntimeError("ASM integrator did not finish the period")
        return out.value, code == _STIFF

    return integrate
