"""Conversions between builtin_interfaces/Time stamps and integer nanoseconds.

Sim time is exact in nanoseconds (counted in physics steps), so stamps are compared as
integers: the lockstep protocol matches a command to its reading by equal stamps.
"""

from builtin_interfaces.msg import Time

NS_PER_S = 1_000_000_000


def to_stamp(ns: int) -> Time:
    return Time(sec=ns // NS_PER_S, nanosec=ns % NS_PER_S)


def stamp_ns(t: Time) -> int:
    return t.sec * NS_PER_S + t.nanosec


def stamp_s(t: Time) -> float:
    """A stamp in seconds (float: for figures and statistics, never for matching)."""
    return seconds(t.sec, t.nanosec)


def seconds(sec: int, nanosec: int) -> float:
    """A stamp's sec and nanosec in seconds (``stamp_s``: one formula, the same bits)."""
    return sec + nanosec * 1e-9
