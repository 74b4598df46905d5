"""argparse ``type=`` converters of the ``arm`` verbs: a number parsed, then checked.

One converter shape for every numeric option, so each states only its condition and the
words of its refusal (argparse turns the refusal into the one-line usage error, exit 2); and
the comma-separated lists of ``arm process`` and ``arm study bounce``.
"""

from __future__ import annotations

import argparse
import math
from collections.abc import Callable

__all__ = ["checked", "domain_id", "finite_float", "fraction", "fractions", "names",
           "non_negative_float", "positive_float", "positive_int", "positive_pair",
           "reflex_gains"]


def checked(kind: type, ok: Callable[[float], bool], refusal: str) -> Callable[[str], float]:
    """A converter: ``kind(text)`` (``int`` or ``float``), refused unless ``ok(value)``.

    ``refusal`` is formatted with ``text`` (the argument as given, repr-quoted) and ``value``;
    text that is not a number of ``kind`` is refused as "not an integer" / "not a number".
    """
    what = "an integer" if kind is int else "a number"

    def convert(text: str):
        try:
            value = kind(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"not {what}: {text!r}") from None
        if not ok(value):
            raise argparse.ArgumentTypeError(refusal.format(text=repr(text), value=value))
        return value

    return convert


positive_float = checked(float, lambda v: math.isfinite(v) and v > 0, "must be positive: {text}")
finite_float = checked(float, math.isfinite, "must be finite: {text}")
non_negative_float = checked(float, lambda v: math.isfinite(v) and v >= 0,
                             "must be a finite number >= 0: {text}")
positive_int = checked(int, lambda v: v >= 1, "must be at least 1, got {value}")
#: A ROS domain id (Fast DDS's ports allow 0-232).
domain_id = checked(int, lambda v: 0 <= v <= 232, "a ROS domain id lies in 0-232, got {value}")
#: A fraction in [0, 1] (a TLAM level: a fraction of k_max).
fraction = checked(float, lambda v: 0.0 <= v <= 1.0, "must lie in [0, 1], got {value:g}")


def names(text: str) -> tuple[str, ...]:
    """Comma-separated names (presets, cockpits), none empty."""
    values = tuple(x.strip() for x in text.split(","))
    if not all(values):
        raise argparse.ArgumentTypeError(f"empty name in {text!r}")
    return values


def fractions(text: str) -> tuple[float, ...]:
    """Comma-separated TLAM levels, each in [0, 1]."""
    try:
        values = tuple(float(x) for x in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(f"not numbers: {text!r}") from None
    if not all(0.0 <= v <= 1.0 for v in values):
        raise argparse.ArgumentTypeError(f"TLAM levels must lie in [0, 1], got {text!r}")
    return values


def reflex_gains(text: str) -> tuple[float, float, float]:
    """``KP,KD,TAU``: a stretch reflex's length gain [-], velocity gain [s] and delay [s]
    (:mod:`arm_impedance.reflex`), each finite and >= 0."""
    try:
        values = tuple(float(x) for x in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(f"not numbers: {text!r}") from None
    if len(values) != 3:
        raise argparse.ArgumentTypeError(f"give three numbers KP,KD,TAU, got {text!r}")
    if not all(math.isfinite(v) and v >= 0.0 for v in values):
        raise argparse.ArgumentTypeError(f"the gains and the delay must be finite and >= 0, "
                                         f"got {text!r}")
    return values


def positive_pair(text: str) -> tuple[float, float]:
    """``A,B``: two positive finite numbers (an actuator's bandwidth [Hz] and damping ratio)."""
    try:
        values = tuple(float(x) for x in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(f"not numbers: {text!r}") from None
    if len(values) != 2 or not all(math.isfinite(v) and v > 0.0 for v in values):
        raise argparse.ArgumentTypeError(f"give two positive numbers, got {text!r}")
    return values
