"""The recorder: ``ros2 bag record`` (Jazzy) to rosbag2-compatible MCAP bags.

:mod:`.node` holds :class:`Recorder`, the rclpy node (discovery, raw subscriptions, drain, bag
writing), and :func:`record`, which runs one in a process: the library call behind ``arm
record``, ``arm_recorder`` and ``python -m arm_rostools.record`` (their arguments:
:mod:`arm_rostools.cli.record`). Which topics are recorded is a
:class:`~arm_rostools.graph_query.TopicFilter`, the selection every tool shares.

The bag format itself is :mod:`arm_rostools.bags` (ROS-free). The node's names are imported on
first use (module ``__getattr__``), so importing the package does not import rclpy. Behaviour:
``docs/rostools/recorder.md``.
"""

from __future__ import annotations

from typing import Any

#: Names of :mod:`.node` (imports rclpy), resolved by :func:`__getattr__`.
_NODE_NAMES = ("Recorder", "record")

__all__ = [*_NODE_NAMES]


def __getattr__(name: str) -> Any:
    if name in _NODE_NAMES:
        from . import node
        return getattr(node, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
