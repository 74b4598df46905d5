"""QoS profiles as rosbag2 Jazzy stores them (metadata version 9).

A profile is a plain ``dict`` in rosbag2's field order::

    history, depth, reliability, durability, deadline{sec,nsec}, lifespan{sec,nsec},
    liveliness, liveliness_lease_duration{sec,nsec}, avoid_ros_namespace_conventions

with the policies spelled as ``rmw_qos_*_policy_to_str`` spells them. MCAP channels carry the
list of profiles as YAML text (``offered_qos_profiles``); metadata.yaml carries the same list
as a YAML sequence. Nothing here imports rclpy; :func:`profile_from_rclpy` is duck-typed.
"""

from __future__ import annotations

from typing import Any

from . import yamlfmt

#: RMW_DURATION_INFINITE as rmw_time_t, what rmw_fastrtps reports for "no deadline" etc.
INFINITE = {"sec": 9223372036, "nsec": 854775807}
_INFINITE_NS = 2**63 - 1

HISTORY = {0: "system_default", 1: "keep_last", 2: "keep_all", 3: "unknown"}
RELIABILITY = {0: "system_default", 1: "reliable", 2: "best_effort", 3: "unknown",
               4: "best_available"}
DURABILITY = {0: "system_default", 1: "transient_local", 2: "volatile", 3: "unknown",
              4: "best_available"}
LIVELINESS = {0: "system_default", 1: "automatic", 2: "manual_by_node", 3: "manual_by_topic",
              4: "unknown", 5: "best_available"}
_FIELDS = ("history", "depth", "reliability", "durability", "deadline", "lifespan", "liveliness",
           "liveliness_lease_duration", "avoid_ros_namespace_conventions")


def _time(ns: int) -> dict[str, int]:
    if ns >= _INFINITE_NS or ns < 0:
        return dict(INFINITE)
    return {"sec": ns // 1_000_000_000, "nsec": ns % 1_000_000_000}


def make_profile(*, history: str = "keep_last", depth: int = 10, reliability: str = "reliable",
                 durability: str = "volatile", deadline_ns: int = _INFINITE_NS,
                 lifespan_ns: int = _INFINITE_NS, liveliness: str = "automatic",
                 liveliness_lease_duration_ns: int = _INFINITE_NS,
                 avoid_ros_namespace_conventions: bool = False) -> dict[str, Any]:
    """A v9 profile dict (defaults: rclcpp's default publisher profile, depth 10)."""
    return {"history": history, "depth": int(depth), "reliability": reliability,
            "durability": durability, "deadline": _time(deadline_ns),
            "lifespan": _time(lifespan_ns), "liveliness": liveliness,
            "liveliness_lease_duration": _time(liveliness_lease_duration_ns),
            "avoid_ros_namespace_conventions": bool(avoid_ros_namespace_conventions)}


def profile_from_rclpy(qos: Any) -> dict[str, Any]:
    """v9 profile dict of an ``rclpy.qos.QoSProfile`` (e.g. ``TopicEndpointInfo.qos_profile``)."""
    def ns(duration: Any) -> int:
        return int(getattr(duration, "nanoseconds", duration))
    return make_profile(
        history=HISTORY.get(int(qos.history), "unknown"), depth=int(qos.depth),
        reliability=RELIABILITY.get(int(qos.reliability), "unknown"),
        durability=DURABILITY.get(int(qos.durability), "unknown"),
        deadline_ns=ns(qos.deadline), lifespan_ns=ns(qos.lifespan),
        liveliness=LIVELINESS.get(int(qos.liveliness), "unknown"),
        liveliness_lease_duration_ns=ns(qos.liveliness_lease_duration),
        avoid_ros_namespace_conventions=bool(qos.avoid_ros_namespace_conventions))


def dump_profiles(profiles: list[dict[str, Any]]) -> str:
    """YAML text of a profile list, as ``rosbag2_storage::serialize_rclcpp_qos_vector``."""
    return yamlfmt.dump([normalize(p) for p in profiles])


def normalize(profile: dict[str, Any]) -> dict[str, Any]:
    """A profile dict in rosbag2 field order, policies as v9 strings (accepts v8 integers)."""
    out: dict[str, Any] = {}
    tables = {"history": HISTORY, "reliability": RELIABILITY, "durability": DURABILITY,
              "liveliness": LIVELINESS}
    for field in _FIELDS:
        if field not in profile:
            raise ValueError(f"QoS profile lacks '{field}'")
        value = profile[field]
        if field in tables:
            if isinstance(value, bool) or not isinstance(value, (int, str)):
                raise ValueError(f"QoS '{field}' is not a policy: {value!r}")
            value = tables[field].get(value, "unknown") if isinstance(value, int) else value
        elif field in ("deadline", "lifespan", "liveliness_lease_duration"):
            value = {"sec": int(value["sec"]), "nsec": int(value["nsec"])}
        elif field == "depth":
            value = int(value)
        else:
            value = bool(value)
        out[field] = value
    return out


def parse_profiles(text: str | list | None) -> list[dict[str, Any]]:
    """Profiles from channel-metadata YAML text (v8 or v9) or an already-parsed list."""
    import yaml
    if text is None or text == "":
        return []
    items = yaml.safe_load(text) if isinstance(text, str) else text
    if items is None:
        return []
    if not isinstance(items, list):
        raise ValueError("offered_qos_profiles is not a list")
    return [normalize(item) for item in items]
