"""ROS graph names: the two rules every tool applies the same way."""

from __future__ import annotations


def qualify(name: str) -> str:
    """The absolute name of a topic or node given relative to the root (``a/b`` -> ``/a/b``)."""
    return name if name.startswith("/") else "/" + name


def is_hidden(name: str) -> bool:
    """Whether a topic or node name is hidden: a part of it starts with ``_`` (as in ROS 2)."""
    return any(part.startswith("_") for part in name.split("/") if part)
