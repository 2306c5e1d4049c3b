"""What every command line of the project shares (no rclpy): the one-line parser, and
the argparse ``type=`` validators of its options (a bad value is argparse's one line,
exit 2, before anything runs), and the defaults of the node YAMLs for help texts."""

from __future__ import annotations

import argparse
import math
import sys
from collections.abc import Callable

from hopper_sim.common.contract import ExitCode

# A value list ("a:b:step" or "a,b,...") longer than this is a typo (a step of 1e-9),
# not a campaign: refused before the list is built (the default sweep has 25 values).
MAX_VALUES = 10_000


class DefaultsHelpFormatter(argparse.RawDescriptionHelpFormatter):
    """Help texts that show each option's default (as ``ArgumentDefaultsHelpFormatter``,
    but not a second time where the text already says it, nor for a flag, an unset
    option or an empty list); descriptions and epilogs keep their own lines."""

    def _get_help_string(self, action: argparse.Action) -> str:
        text = action.help or ""
        default = action.default
        shown = default is not None and default is not False and default != []
        if "default" in text or not action.option_strings or not shown:
            return text
        if default is argparse.SUPPRESS:
            return text
        return f"{text} (default: %(default)s)"


class DefaultsRawTextFormatter(DefaultsHelpFormatter, argparse.RawTextHelpFormatter):
    """``DefaultsHelpFormatter`` keeping the help texts' own lines too."""


class OneLineParser(argparse.ArgumentParser):
    """argparse, but a bad argument is one line on stderr and exit code 2 (no usage
    block): ``PROG: error: what was wrong (see PROG --help)``; the help shows every
    option's default (``DefaultsHelpFormatter``)."""

    def __init__(self, *args, **kwargs):
        formatter = kwargs.get("formatter_class")
        if formatter in (None, argparse.HelpFormatter, argparse.RawDescriptionHelpFormatter):
            kwargs["formatter_class"] = DefaultsHelpFormatter
        elif formatter is argparse.RawTextHelpFormatter:
            kwargs["formatter_class"] = DefaultsRawTextFormatter
        super().__init__(*args, **kwargs)

    def error(self, message: str):
        print(f"{self.prog}: error: {one_line(message)} (see {self.prog} --help)", file=sys.stderr)
        raise SystemExit(ExitCode.USAGE)


def one_line(text: str) -> str:
    """``text`` with control characters (a newline in an argument...) shown escaped."""
    return "".join(c if c.isprintable() else repr(c)[1:-1] for c in text)


def input_errors_in_one_line(prog: str, run: Callable[[], int], errors: tuple = ()) -> int:
    """``run()``'s exit code; an input it refuses is one line on stderr naming ``prog``
    and exit 2, never a traceback. ``errors``: the exceptions that say so (by default a
    bad file, value or YAML: the project's ParameterError, OSError, KeyError, ValueError,
    YAMLError)."""
    import yaml

    from hopper_sim.common.param_spec import ParameterError

    errors = errors or (ParameterError, OSError, KeyError, ValueError, yaml.YAMLError)
    try:
        return run()
    except errors as e:
        print(f"{prog}: {' '.join(str(e).split())}", file=sys.stderr)  # YAML errors span lines
        return ExitCode.USAGE


# ------------------------------------------------------------------ the validators
Bad = argparse.ArgumentTypeError


def finite_float(text: str) -> float:
    """A finite number (not nan, not +-inf, not beyond a double's range)."""
    try:
        value = float(text)
    except ValueError:
        raise Bad(f"{text!r} is not a number") from None
    if not math.isfinite(value):
        raise Bad(f"{text!r}: must be a finite number")
    return value


def float_in(lo: float, hi: float, unit: str = "", why: str = "") -> Callable[[str], float]:
    """A finite number in [lo, hi] (``why``: the reason for the range, said with it)."""

    def check(text: str) -> float:
        value = finite_float(text)
        if not lo <= value <= hi:
            unit_ = f" {unit}" if unit else ""
            raise Bad(
                f"{text!r}: must lie in [{lo:g}, {hi:g}]{unit_}" + (f" ({why})" if why else "")
            )
        return value

    return check


def positive_float(text: str) -> float:
    """A finite number > 0."""
    value = finite_float(text)
    if not value > 0:
        raise Bad(f"{text!r}: must be > 0")
    return value


def int_in(lo: int, hi: int | None = None) -> Callable[[str], int]:
    """A whole number in [lo, hi] (no upper bound for ``hi`` None)."""

    def check(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise Bad(f"{text!r} is not a whole number") from None
        if value < lo or (hi is not None and value > hi):
            raise Bad(f"{text!r}: must be >= {lo}" + (f" and <= {hi}" if hi is not None else ""))
        return value

    return check


def float_list(text: str) -> list[float]:
    """'a,b,...': one or more finite numbers separated by commas."""
    items = text.split(",")
    if len(items) > MAX_VALUES:
        raise Bad(f"{text[:40]!r}...: more than {MAX_VALUES} values")
    try:
        return [finite_float(x) for x in items]
    except Bad:
        raise Bad(f"{text!r}: must be finite numbers separated by commas") from None


def count_list(text: str) -> list[int]:
    """'a,b,...' of whole numbers >= 1; '' (or only commas) is the empty list."""
    try:
        return [int_in(1, MAX_VALUES)(x.strip()) for x in text.split(",") if x.strip()]
    except Bad:
        raise Bad(f"{text!r}: must be whole numbers >= 1 separated by commas") from None


def number_grid(lo: float = -math.inf, hi: float = math.inf) -> Callable[[str], list[float]]:
    """'a:b:step' (a..b inclusive, step > 0, a <= b) or 'a,b,...': finite numbers, each
    in [lo, hi], at most ``MAX_VALUES`` of them."""

    def check(text: str) -> list[float]:
        values = parse_number_grid(text)
        outside = [v for v in values if not lo <= v <= hi]
        if outside:
            raise Bad(f"{text!r}: {outside[0]:g} lies outside [{lo:g}, {hi:g}]")
        return values

    return check


def parse_number_grid(text: str) -> list[float]:
    """'a:b:step' or 'a,b,...' as numbers (``number_grid`` without a range)."""
    if ":" not in text:
        return float_list(text)
    bad = Bad(f"{text!r}: must be a:b:step (finite, step > 0, a <= b) or a,b,...")
    try:
        a, b, step = (finite_float(x) for x in text.split(":"))
    except (Bad, ValueError):
        raise bad from None
    if not (step > 0 and a <= b):
        raise bad
    count = math.ceil((b + step / 2 - a) / step)
    if not math.isfinite(count) or count > MAX_VALUES:
        raise Bad(f"{text!r}: more than {MAX_VALUES} values")
    import numpy as np  # only here: every command line imports this module

    return [float(v) for v in np.round(np.arange(a, b + step / 2, step), 6)]


def grid_entry(text: str) -> tuple[str, list[float]]:
    """'NAME=V1,V2,...' (a parameter and its values) as (NAME, [V1, V2, ...])."""
    name, eq, values = text.partition("=")
    if not (eq and name.isidentifier()):
        raise Bad(f"{text!r}: must be NAME=V1,V2,... (e.g. k=0.5,1,2)")
    try:
        return name, float_list(values)
    except Bad:
        raise Bad(f"{text!r}: the values must be finite numbers, e.g. k=0.5,1,2") from None


def spec_value(specs, name: str) -> Callable[[str], float]:
    """A number the node parameter ``name`` of ``specs`` accepts (its type and range:
    the parameter's own ``Spec``, the one source of its limits)."""
    from hopper_sim.common.param_spec import ParameterError

    spec = next(s for s in specs if s.name == name)

    def check(text: str) -> float:
        value = finite_float(text)
        try:
            return spec.check(int(value) if spec.kind is int and value.is_integer() else value)
        except ParameterError:
            raise Bad(f"{text!r}: must be {spec.allowed()} (parameter '{name}')") from None

    return check


# ------------------------------------------------------------------ help texts
def yaml_default(role: str, name: str) -> str:
    """'150 in asm_node.yaml': the value a node of ``role`` runs with unless told
    otherwise, read from its parameter file, so a help text cannot disagree with it."""
    from hopper_sim.common.contract import ROLES
    from hopper_sim.common.param_spec import load_ros_params_yaml

    r = ROLES[role]
    value = load_ros_params_yaml(r.params_file, r.node_name)[name]
    shown = f"{value:g}" if isinstance(value, float) else str(value)
    return f"{shown} in {r.params_file.name}"
