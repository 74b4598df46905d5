"""The recorder: ``ros2 bag record`` (Jazzy) to rosbag2-compatible MCAP bags.

- :mod:`.topic_filter`: which topics are recorded (explicit list, regex, ``--all``, hidden
  topics, exclude); pure, no ROS;
- :mod:`.node`: :class:`Recorder`, the rclpy node (discovery, raw subscriptions, drain, bag
  writing), :func:`record` and :func:`main` (``arm_recorder``, ``python -m
  arm_rostools.record``).

The bag format itself is :mod:`arm_rostools.bags` (ROS-free). The node's names are imported on
first use (module ``__getattr__``), so the topic filter imports without rclpy. Behaviour:
``docs/rostools/recorder.md``.
"""

from __future__ import annotations

from typing import Any

from .topic_filter import TopicFilter, TopicSelectionError, is_hidden, qualify

#: Names of :mod:`.node` (imports rclpy), resolved by :func:`__getattr__`.
_NODE_NAMES = ("Recorder", "main", "record")

__all__ = ["TopicFilter", "TopicSelectionError", "is_hidden", "qualify", *_NODE_NAMES]


def __getattr__(name: str) -> Any:
    if name in _NODE_NAMES:
        from . import node
        return getattr(node, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
