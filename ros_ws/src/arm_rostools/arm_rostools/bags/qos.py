"""QoS profiles as rosbag2 stores them, read in every form rosbag2 has written.

A profile is a plain ``dict`` in rosbag2's field order::

    history, depth, reliability, durability, deadline{sec,nsec}, lifespan{sec,nsec},
    liveliness, liveliness_lease_duration{sec,nsec}, avoid_ros_namespace_conventions

with the policies spelled as ``rmw_qos_*_policy_to_str`` spells them (the v9 form, which we
write). Forms read (rosbag2 ``rosbag2_storage/src/rosbag2_storage/qos.cpp`` and
``yaml.hpp``, Jazzy; ``rosbag2_transport/src/rosbag2_transport/qos.cpp``, Humble):

* metadata version 9 (Jazzy): metadata.yaml holds a YAML sequence of profiles with string
  policies; MCAP channels hold the same list as YAML text;
* versions 4-8 (Foxy to Iron, and Jazzy reading them): metadata.yaml and the channels hold
  YAML *text* of the list with integer policies (``rmw_qos_*_policy_t`` values); rosbag2
  auto-detects the form from ``history`` being an integer, and so do we;
* an empty string (``''``; nothing recorded, e.g. bags converted from sqlite3) is no profile;
* the "infinite" durations Foxy-era middlewares reported (Fast DDS ``{2147483647,
  4294967295}``, Connext ``{2147483647, 2147483647}``) mean RMW_DURATION_INFINITE, as
  rosbag2's ``convert<rmw_time_t>::decode`` maps them.

Nothing here imports rclpy; :func:`profile_from_rclpy` is duck-typed.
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
#: Foxy-era "infinite" durations (sec, nsec) that rosbag2 reads as RMW_DURATION_INFINITE.
_FOXY_INFINITE = {(0x7FFFFFFF, 0xFFFFFFFF), (0x7FFFFFFF, 0x7FFFFFFF)}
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


def _duration(value: Any) -> dict[str, int]:
    if not isinstance(value, dict):
        raise ValueError(f"QoS duration is not a {{sec, nsec}} map: {value!r}")
    sec, nsec = int(value["sec"]), int(value["nsec"])
    if (sec, nsec) in _FOXY_INFINITE:
        return dict(INFINITE)
    return {"sec": sec, "nsec": nsec}


def normalize(profile: dict[str, Any]) -> dict[str, Any]:
    """A profile dict in rosbag2 field order, policies as v9 strings (accepts the integer
    policies of versions 4-8; a name rmw does not know reads as "unknown", as
    ``rmw_qos_*_policy_from_str`` does)."""
    if not isinstance(profile, dict):
        raise ValueError(f"QoS profile is not a map: {profile!r}")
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
            if isinstance(value, int):
                value = tables[field].get(value, "unknown")
            elif value not in tables[field].values():
                value = "unknown"
        elif field in ("deadline", "lifespan", "liveliness_lease_duration"):
            value = _duration(value)
        elif field == "depth":
            value = int(value)
        else:
            value = bool(value)
        out[field] = value
    return out


def parse_profiles(text: str | list | None) -> list[dict[str, Any]]:
    """Profiles from any stored form (module docstring): YAML text of versions 4-9, an
    already-parsed list (metadata.yaml version 9), ``''`` or None (no profile)."""
    import yaml
    if text is None or (isinstance(text, str) and text.strip() == ""):
        return []
    if isinstance(text, str):
        try:
            items = yaml.safe_load(text)
        except yaml.YAMLError:
            raise ValueError("offered_qos_profiles is not valid YAML") from None
    else:
        items = text
    if items is None:
        return []
    if not isinstance(items, list):
        raise ValueError("offered_qos_profiles is not a list")
    return [normalize(item) for item in items]


def stored_form(value: str | list | None) -> str:
    """Which form a stored ``offered_qos_profiles`` value has: "none" (absent or empty),
    "v9" (string policies) or "v4-v8" (integer policies, rosbag2 before Jazzy)."""
    import yaml
    if value is None or (isinstance(value, str) and value.strip() == ""):
        return "none"
    try:
        items = yaml.safe_load(value) if isinstance(value, str) else value
    except yaml.YAMLError:
        return "v9"  # unreadable: parse_profiles reports it
    if not items or not isinstance(items, list) or not isinstance(items[0], dict):
        return "none" if not items else "v9"
    history = items[0].get("history")
    return "v4-v8" if isinstance(history, int) and not isinstance(history, bool) else "v9"
