"""Place the ASM attractors from a characterization of the body (no rclpy).

The paper couples its two attractors (27.5 and 42.5 rad/s, Eq. 13) to the two
behavioural primitives it read off Figs. 4-6 by hand: "at low frequencies ... the robot
has tendency to change direction at low travelling speed; at high frequencies ... to keep
going in the same direction at high travelling speed" (Sec. 3.2). Here the machine does
it for any body. Every probed omega of ``characterization.csv`` is classed as

- ``unstable``: the run ended with a non-foot part on the ground;
- ``still``: D_m below ``still_speed_m_s`` (the paper's "can barely move");
- ``slow`` or ``fast``: the moving probes split in two by travelling speed (the split of
  log D_m with the largest between-group variance, Otsu's rule), if the two groups differ
  by at least ``min_speed_ratio``; otherwise they are all ``moving`` (one primitive).

The speed is what separates the paper's two primitives in every body we calibrated; the
direction measures (sigma_theta, sigma_phi) are reported per band, not used to split,
because a 10 s run's direction statistics are noisy at low speed. Neighbouring omegas of
one class form a band (a lone probe of another class inside a band is taken as noise),
and each slow, fast or moving band of at least ``min_probes`` probes below the first
unstable omega gets one attractor at its centre: the paper's rule "couple the primitives
with the attractors", done by the machine.
"""

from __future__ import annotations

import csv
import math
from dataclasses import dataclass
from pathlib import Path

STILL_SPEED_M_S = 0.001  # "barely move": under 1 mm/s (same reading as calibration.yaml)
MIN_SPEED_RATIO = 2.0  # "higher travelling speed": at least 2x (calibration.yaml)
PRIMITIVES = ("slow", "fast", "moving")


@dataclass(frozen=True)
class Band:
    kind: str  # still | slow | fast | moving | unstable
    lo_rad_s: float
    hi_rad_s: float
    n_probes: int
    mean_speed_m_s: float = math.nan
    mean_sigma_theta_rad: float = math.nan

    @property
    def centre_rad_s(self) -> float:
        return (self.lo_rad_s + self.hi_rad_s) / 2.0

    def describe(self) -> str:
        text = f"{self.kind} {self.lo_rad_s:g}-{self.hi_rad_s:g}"
        if self.kind in PRIMITIVES:
            text += (
                f" ({self.mean_speed_m_s * 1e3:.1f} mm/s, "
                f"sigma_theta {self.mean_sigma_theta_rad:.2f} rad)"
            )
        return text


class PlacementError(ValueError):
    """The characterization does not show the bands an ASM needs."""


def speed_split(speeds: list[float], min_ratio: float) -> float | None:
    """The speed dividing slow from fast (Otsu on log speed), or None if the two groups
    are less than ``min_ratio`` apart (one kind of motion)."""
    logs = sorted(math.log(v) for v in speeds)
    best, best_var = None, -1.0
    for i in range(1, len(logs)):
        lo, hi = logs[:i], logs[i:]
        m_lo, m_hi = sum(lo) / len(lo), sum(hi) / len(hi)
        var = len(lo) * len(hi) * (m_hi - m_lo) ** 2
        if var > best_var:
            best, best_var = (i, m_lo, m_hi), var
    if best is None or best[2] - best[1] < math.log(min_ratio):
        return None
    i = best[0]
    return math.exp((logs[i - 1] + logs[i]) / 2)


def bands(
    rows: list[dict],
    still_speed_m_s: float = STILL_SPEED_M_S,
    min_speed_ratio: float = MIN_SPEED_RATIO,
) -> list[Band]:
    """Bands of neighbouring probed omegas of one class, in increasing omega."""
    rows = sorted(rows, key=lambda r: float(r["omega_rad_s"]))
    omegas = [float(r["omega_rad_s"]) for r in rows]
    speed = [float(r["D_m_m"]) for r in rows]
    unstable = [bool(int(float(r["unstable"]))) for r in rows]
    moving = [
        not u and math.isfinite(v) and v >= still_speed_m_s
        for u, v in zip(unstable, speed, strict=True)
    ]
    split = speed_split([v for v, m in zip(speed, moving, strict=True) if m], min_speed_ratio)
    kinds = []
    for u, m, v in zip(unstable, moving, speed, strict=True):
        if u:
            kinds.append("unstable")
        elif not m:
            kinds.append("still")
        else:
            kinds.append("moving" if split is None else ("fast" if v > split else "slow"))
    # A single probe between two neighbours of one other class is noise of a 10 s run.
    for i in range(1, len(kinds) - 1):
        if kinds[i - 1] == kinds[i + 1] != kinds[i] and kinds[i] != "unstable":
            kinds[i] = kinds[i - 1]
    out: list[Band] = []
    start = 0
    for i in range(1, len(kinds) + 1):
        if i == len(kinds) or kinds[i] != kinds[start]:
            part = rows[start:i]
            out.append(
                Band(
                    kinds[start],
                    omegas[start],
                    omegas[i - 1],
                    i - start,
                    _mean(part, "D_m_m"),
                    _mean(part, "sigma_theta_rad"),
                )
            )
            start = i
    return out


def _mean(rows: list[dict], key: str) -> float:
    vals = [float(r[key]) for r in rows if math.isfinite(float(r[key]))]
    return sum(vals) / len(vals) if vals else math.nan


def attractors_from_bands(found: list[Band], min_probes: int = 2) -> list[float]:
    """One attractor per primitive band (at least ``min_probes`` probes) below the first
    unstable omega."""
    first_unstable = min((b.lo_rad_s for b in found if b.kind == "unstable"), default=math.inf)
    chosen = [
        round(b.centre_rad_s, 3)
        for b in found
        if b.kind in PRIMITIVES and b.n_probes >= min_probes and b.hi_rad_s < first_unstable
    ]
    if len(chosen) < 2:
        raise PlacementError(
            "the characterization shows fewer than two behavioural bands to couple attractors "
            "with: " + ", ".join(b.describe() for b in found)
        )
    return chosen


def read_characterization(path: str | Path) -> list[dict]:
    try:
        with open(path, newline="") as f:
            rows = list(csv.DictReader(f))
    except OSError as e:
        raise PlacementError(f"{path}: {e.strerror}") from e
    need = {"omega_rad_s", "D_m_m", "sigma_theta_rad", "unstable"}
    if not rows or not need <= set(rows[0]):
        raise PlacementError(f"{path}: not a characterization.csv (needs {sorted(need)})")
    return rows


def auto_attractors(path: str | Path) -> tuple[list[float], list[Band]]:
    found = bands(read_characterization(path))
    return attractors_from_bands(found), found
