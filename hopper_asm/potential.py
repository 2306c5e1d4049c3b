"""The ASM potential with N attractors (paper Eq. 13 generalised):
U(omega) = prod_i (omega - a_i)^2, minima (attractors) at a_i, maxima between them."""

from __future__ import annotations

from bisect import bisect_left
from collections.abc import Callable

import numpy as np
from numpy.polynomial import polynomial as P


def horner_source(coeffs, x: str, acc: str, indent: int = 4) -> list[str]:
    """Source lines setting ``acc`` to the polynomial of ``coeffs`` (lowest power first)
    at ``x``, in plain floats: Horner's rule written out, acc = c_n, acc = acc x + c_n-1,
    ..., acc x + c_0, the same operations in the same order as the loop it replaced (the
    same bits for every finite x)."""
    pad = " " * indent
    lines = [f"{pad}{acc} = {float(coeffs[-1])!r}"]  # repr: the exact double
    lines += [f"{pad}{acc} = {acc} * {x} + {float(c)!r}" for c in coeffs[-2::-1]]
    return lines


def _horner(coeffs) -> Callable[[float], float]:
    """``p(w)`` for the polynomial of ``coeffs`` (``horner_source``); the ASM's step took
    62 us with a loop over the coefficients, 50 us with this."""
    scope: dict = {}
    source = ["def p(w):", *horner_source(coeffs, "w", "acc"), "    return acc"]
    exec("\n".join(source), scope)  # noqa: S102 - built from floats
    return scope["p"]


class Potential:
    """``gradient(w)`` and ``curvature(w)``: dU/domega and d2U/domega2 at omega ``w``
    (rad/s); ``basin(w)``: the index of the attractor whose basin holds it."""

    def __init__(self, attractors_rad_s: list[float]):
        a = sorted(float(x) for x in attractors_rad_s)
        if not a:
            raise ValueError("at least one attractor is needed")
        if len(set(a)) != len(a):
            raise ValueError(f"attractors must be distinct: {a}")
        self.attractors = np.array(a)
        root_poly = P.polyfromroots(a)  # prod (w - a_i)
        self.u = P.polymul(root_poly, root_poly)
        self.du = P.polyder(self.u)
        self.d2u = P.polyder(self.du)
        # dU/domega and d2U/domega2 (asm.midpoint_flow writes them into its loop)
        self.gradient = _horner(self.du)
        self.curvature = _horner(self.d2u)
        # Basin boundaries: the maxima of U between neighbouring attractors, sorted. The
        # roots of U' include the attractors themselves, found a little off (10.0000000000002
        # for 10), so the maximum is the root between two attractors where U is highest.
        crit = np.sort(np.real(P.polyroots(self.du)))
        self.boundaries = np.array(
            [
                max((c for c in crit if lo < c < hi), key=self.value)
                for lo, hi in zip(a[:-1], a[1:], strict=True)
            ]
        )
        self._boundaries = [float(b) for b in self.boundaries]

    def value(self, w: float) -> float:
        return float(P.polyval(w, self.u))

    def basin(self, w: float) -> int:
        """Index of the attractor whose basin holds ``w`` (finite; ``np.searchsorted``'s
        answer, from a list: ~0.2 us against ~2 us a control period)."""
        return bisect_left(self._boundaries, w)
