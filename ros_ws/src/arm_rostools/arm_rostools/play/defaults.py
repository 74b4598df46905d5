"""The player's defaults that its command line shows (``arm play --help``), kept apart from
the rclpy node (:mod:`.node`) so that building a parser does not import rclpy."""

from __future__ import annotations

__all__ = ["DEFAULT_CLOCK_HZ", "DEFAULT_NODE_NAME"]

DEFAULT_NODE_NAME = "trace_player"
#: ``--clock`` without a value (rosbag2's default).
DEFAULT_CLOCK_HZ = 40.0
