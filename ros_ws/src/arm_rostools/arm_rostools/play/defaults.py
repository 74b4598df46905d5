"""The player's defaults that its command line shows (``arm play --help``), kept apart from
the rclpy node (:mod:`.node`) so that building a parser does not import rclpy."""

from __future__ import annotations

__all__ = ["DEFAULT_CLOCK_HZ", "DEFAULT_LAG_WARNING_S", "DEFAULT_NODE_NAME", "DEFAULT_STATUS_HZ"]

#: One name whatever starts the player (``arm play``, ``python -m arm_rostools.play``,
#: ``arm run``'s graph): its services are ``/player/pause`` etc. (docs/decisions.md, "The
#: player's node name").
DEFAULT_NODE_NAME = "player"
#: ``--clock`` without a value (rosbag2's default).
DEFAULT_CLOCK_HZ = 40.0
#: Lag behind the clock above which the player warns [s of wall time]. A 1 kHz replay on the
#: loaded 2-core development machine is late by a few ms at most (docs/rostools/player.md,
#: "Timing": p99 110-280 us), so half a second is far outside that, yet short against a trace.
DEFAULT_LAG_WARNING_S = 0.5
#: Redraws per second of the status line on a terminal [Hz].
DEFAULT_STATUS_HZ = 4.0
