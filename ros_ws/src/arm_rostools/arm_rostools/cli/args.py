"""argparse pieces shared by the verbs: numbers with a range (one wording for every error) and
the options several verbs take."""

from __future__ import annotations

import argparse
import math
from collections.abc import Callable


def _ranged(kind: type, accept: Callable[[float], bool],
            requirement: str) -> Callable[[str], float]:
    noun = "an integer" if kind is int else "a number"

    def parse(text: str):
        try:
            value = kind(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"not {noun}: {text!r}") from None
        if not (math.isfinite(value) and accept(value)):
            raise argparse.ArgumentTypeError(f"must be {requirement}, got {text!r}")
        return value

    parse.__name__ = requirement.replace(" ", "_").replace("-", "_")
    return parse


#: A number > 0 (a rate, a frequency, a timeout).
positive_float = _ranged(float, lambda v: v > 0, "a positive number")
#: A duration in seconds >= 0 (an offset, a delay, a spin time).
seconds = _ranged(float, lambda v: v >= 0, "a non-negative number of seconds")
#: An integer > 0 (a message count, a window).
positive_int = _ranged(int, lambda v: v > 0, "a positive integer")
#: An integer >= 0 (a depth, a truncation length; 0 usually means "off").
non_negative_int = _ranged(int, lambda v: v >= 0, "a non-negative integer")
#: A ROS domain id (0..232).
domain_id = _ranged(int, lambda v: 0 <= v <= 232, "a ROS domain id 0..232")


def add_spin_time(parser: argparse.ArgumentParser, default: float) -> None:
    """``--spin-time S``: how long a listing lets discovery run before it prints."""
    parser.add_argument("--spin-time", type=seconds, default=default, metavar="S",
                        help=f"discovery time before printing (default {default:g} s: localhost "
                             "discovery sometimes needs up to ~3 s to find every node)")


def add_no_daemon(parser: argparse.ArgumentParser) -> None:
    """``--no-daemon``: ask a fresh node, not the domain's discovery daemon (ros2cli's)."""
    parser.add_argument("--no-daemon", action="store_true",
                        help="do not use (or start) the discovery daemon: a fresh node asks "
                             "the graph, as the first command in a domain does")
