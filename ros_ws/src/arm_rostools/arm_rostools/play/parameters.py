"""The player's parameter values: a value of any ROS parameter type as its default's type,
and the per-topic subscriber counts of ``wait_for_topic_subscribers``."""

from __future__ import annotations

from typing import Any

from ..errors import ParameterError

__all__ = ["coerce", "topic_counts"]


def coerce(name: str, value: Any, default: Any) -> Any:
    """A parameter value as the type of its default (``-p rate:=2`` is a float rate)."""
    try:
        if value is None:
            return default
        if isinstance(default, bool):
            if isinstance(value, bool):
                return value
        elif isinstance(default, int):
            if isinstance(value, int) and not isinstance(value, bool):
                return value
        elif isinstance(default, float):
            if isinstance(value, (int, float)) and not isinstance(value, bool):
                return float(value)
        elif isinstance(default, str):
            if isinstance(value, str):
                return value
        elif isinstance(default, list):
            if isinstance(value, (list, tuple)) and all(isinstance(v, str) for v in value):
                return list(value)
            if isinstance(value, str):  # a single topic
                return [value]
    except (TypeError, ValueError):
        pass
    raise ParameterError(f"parameter '{name}': {value!r} is not a {type(default).__name__}")


def topic_counts(entries: list[str]) -> dict[str, int]:
    """``["/a=3", "/b=1"]`` → ``{"/a": 3, "/b": 1}`` (``wait_for_topic_subscribers``).

    Raises:
        ParameterError: An entry that is not ``TOPIC=N`` with N >= 0.
    """
    out = {}
    for entry in entries:
        topic, sep, count = str(entry).rpartition("=")
        try:
            n = int(count)
        except ValueError:
            n = -1
        if not sep or not topic or n < 0:
            raise ParameterError(f"wait_for_topic_subscribers: {entry!r} is not TOPIC=N with "
                                 "N >= 0")
        out[topic] = n
    return out
