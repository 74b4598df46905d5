"""QoS between rclpy and the recorded profiles, and the two adaptations rosbag2 makes.

- :func:`to_rclpy`: an rclpy ``QoSProfile`` from a v9 profile dict (:mod:`.bags.qos`);
- :func:`adapt_offer_to_recorded_offers` (the player): what to offer for a topic recorded
  with some publishers' profiles;
- :func:`adapt_request_to_offers` (the recorder, the test collector, ``arm topic echo``): a
  subscription that matches every publisher's offer: reliable only if all offer reliable,
  transient local only if all do.

rosbag2 behaviour and our one deliberate difference are in ``docs/rostools/player.md``.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from typing import Any

from .bags import qos as bag_qos

NS_PER_S = 1_000_000_000
#: rclcpp's default history depth, also rosbag2's default for adapted offers.
ROSBAG2_DEFAULT_DEPTH = 10

_ENUMS = {"system_default": "SYSTEM_DEFAULT", "keep_last": "KEEP_LAST", "keep_all": "KEEP_ALL",
          "reliable": "RELIABLE", "best_effort": "BEST_EFFORT",
          "transient_local": "TRANSIENT_LOCAL", "volatile": "VOLATILE",
          "best_available": "BEST_AVAILABLE", "automatic": "AUTOMATIC",
          "manual_by_topic": "MANUAL_BY_TOPIC"}


def to_rclpy(profile: dict):
    """The rclpy ``QoSProfile`` of a v9 profile dict (infinite durations stay unspecified)."""
    from rclpy.duration import Duration
    from rclpy.qos import (
        DurabilityPolicy,
        HistoryPolicy,
        LivelinessPolicy,
        QoSProfile,
        ReliabilityPolicy,
    )

    def enum(cls, value, fallback):
        name = _ENUMS.get(str(value))
        return getattr(cls, name, fallback) if name else fallback

    kwargs: dict[str, Any] = {
        "history": enum(HistoryPolicy, profile["history"], HistoryPolicy.KEEP_LAST),
        "depth": max(1, int(profile["depth"])),
        "reliability": enum(ReliabilityPolicy, profile["reliability"],
                            ReliabilityPolicy.RELIABLE),
        "durability": enum(DurabilityPolicy, profile["durability"], DurabilityPolicy.VOLATILE),
        "liveliness": enum(LivelinessPolicy, profile["liveliness"],
                           LivelinessPolicy.SYSTEM_DEFAULT),
    }
    for key in ("deadline", "lifespan", "liveliness_lease_duration"):
        t = profile[key]
        ns = int(t["sec"]) * NS_PER_S + int(t["nsec"])
        if 0 < ns < 2**62 and int(t["sec"]) < 2**31 - 1:  # finite: else "unspecified"
            kwargs[key] = Duration(nanoseconds=ns)
    return QoSProfile(**kwargs)


def adapt_offer_to_recorded_offers(profiles: Sequence[dict], *, reliable: bool = False,
                                   depth: int = 0, keep_all: bool = False) -> dict:
    """The profile to offer for a topic recorded with ``profiles`` (v9 dicts).

    rosbag2's ``adapt_offer_to_recorded_offers``: the recorded profile when all publishers
    offered the same policies, else rclcpp's default (reliable, volatile); unlike rosbag2 the
    recorded history and depth are kept (depth at least 10). Then the overrides: ``reliable``,
    ``keep_all``, or keep-last ``depth`` > 0. Returns a v9 profile dict.
    """
    keys = ("reliability", "durability", "deadline", "liveliness", "liveliness_lease_duration")
    if profiles and all(all(p[k] == profiles[0][k] for k in keys) for p in profiles):
        out = dict(profiles[0])
        if out["history"] != "keep_all":
            out["history"] = "keep_last"
            out["depth"] = max(int(out["depth"]), ROSBAG2_DEFAULT_DEPTH)
    else:
        out = bag_qos.make_profile(depth=ROSBAG2_DEFAULT_DEPTH)
    if reliable:
        out["reliability"] = "reliable"
    if keep_all:
        out["history"] = "keep_all"
    elif depth > 0:
        out["history"] = "keep_last"
        out["depth"] = int(depth)
    return out


def adapt_request_to_offers(publishers: Iterable, depth: int = 10000, *,
                            keep_all_if_reliable: bool = False):
    """A subscription ``QoSProfile`` compatible with every publisher (``TopicEndpointInfo``).

    Reliable only if all offer reliable, transient local only if all do (rosbag2's
    ``adapt_request_to_offers``). History does not affect compatibility: with
    ``keep_all_if_reliable`` a reliable request keeps all, so the middleware holds back (does
    not acknowledge) samples not taken yet and a reliable publisher with enough history never
    loses one to a slow reader; otherwise keep-last ``depth``. With no publisher: reliable,
    volatile.
    """
    from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

    pubs = list(publishers)
    reliable = all(int(p.qos_profile.reliability) == int(ReliabilityPolicy.RELIABLE)
                   for p in pubs)
    latched = bool(pubs) and all(
        int(p.qos_profile.durability) == int(DurabilityPolicy.TRANSIENT_LOCAL) for p in pubs)
    keep_all = reliable and keep_all_if_reliable
    return QoSProfile(history=HistoryPolicy.KEEP_ALL if keep_all else HistoryPolicy.KEEP_LAST,
                      depth=max(1, int(depth)),
                      reliability=(ReliabilityPolicy.RELIABLE if reliable
                                   else ReliabilityPolicy.BEST_EFFORT),
                      durability=(DurabilityPolicy.TRANSIENT_LOCAL if latched
                                  else DurabilityPolicy.VOLATILE))


def reliable_volatile(depth: int):
    """Keep-last ``depth``, reliable, volatile: the default of a collector subscription."""
    from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=int(depth),
                      reliability=ReliabilityPolicy.RELIABLE,
                      durability=DurabilityPolicy.VOLATILE)


def clock_qos():
    """rclcpp's ``ClockQoS``: keep-last 1, best effort, volatile (``/clock``)."""
    from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1,
                      reliability=ReliabilityPolicy.BEST_EFFORT,
                      durability=DurabilityPolicy.VOLATILE)
