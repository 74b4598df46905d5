"""Sample time: ``builtin_interfaces/Time`` <-> integer nanoseconds (no rounding anywhere)."""

from __future__ import annotations

from builtin_interfaces.msg import Time

NS_PER_S = 1_000_000_000


def stamp_from_ns(ns: int) -> Time:
    """The header stamp of sample time ``ns`` [ns since the log's time origin]."""
    ns = int(ns)
    return Time(sec=ns // NS_PER_S, nanosec=ns % NS_PER_S)


def ns_from_stamp(stamp: Time) -> int:
    """Integer nanoseconds of a header stamp."""
    return int(stamp.sec) * NS_PER_S + int(stamp.nanosec)
