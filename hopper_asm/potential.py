"""The ASM potential with N attractors (paper Eq. 13 generalised):
U(omega) = prod_i (omega - a_i)^2, minima (attractors) at a_i, maxima between them."""

from __future__ import annotations

from bisect import bisect_left

import numpy as np
from numpy.polynomial import polynomial as P


class Potential:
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
        # Highest power first, as plain floats, for Horner in the integrator's inner loop.
        self._du_desc = [float(c) for c in self.du[::-1]]
        self._d2u_desc = [float(c) for c in self.d2u[::-1]]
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

    def gradient(self, w: float) -> float:
        """dU/domega; Horner in plain floats (called in the integrator's inner loop)."""
        acc = 0.0
        for c in self._du_desc:
            acc = acc * w + c
        return acc

    def curvature(self, w: float) -> float:
        acc = 0.0
        for c in self._d2u_desc:
            acc = acc * w + c
        return acc

    def basin(self, w: float) -> int:
        """Index of the attractor whose basin holds ``w`` (finite; ``np.searchsorted``'s
        answer, from a list: ~0.2 us against ~2 us a control period)."""
        return bisect_left(self._boundaries, w)
