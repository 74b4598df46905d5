"""Sample time: ``builtin_interfaces/Time`` <-> integer nanoseconds (no rounding anywhere)."""

from __future__ import annotations

from builtin_interfaces.msg import Time

NS_PER_S = 1_000_000_000


def split_ns(ns: int) -> tuple[int, int]:
    """``(sec, nanosec)`` of integer nanoseconds, as a Time or Duration holds them."""
    return divmod(int(ns), NS_PER_S)


def stamp_from_ns(ns: int) -> Time:
    """The header stamp of sample time ``ns`` [ns since the log's time origin]."""
    sec, nanosec = split_ns(ns)
    return Time(sec=sec, nanosec=nanosec)


def ns_from_stamp(stamp: Time) -> int:
    """Integer nanoseconds of a header stamp."""
    return int(stamp.sec) * NS_PER_S + int(stamp.nanosec)
