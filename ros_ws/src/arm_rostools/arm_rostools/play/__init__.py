"""The trace player: ``ros2 bag play`` (Jazzy) for our bags and for collective-lever CSV logs.

One job per module, as rosbag2 splits its player:

- :mod:`.source`: what to play (:func:`load_source`: a bag, a bare ``.mcap``, or a file an
  entry-point loader of :data:`SOURCE_LOADERS_GROUP` reads);
- :mod:`.clock`: :class:`PlaybackClock`, bag time driven by the steady clock;
- :mod:`.timer`: :class:`SpinTimer`, precise waits for the play thread;
- :mod:`.playback`: :class:`Playback`, the play loop (rate, offset, delay, pause, step, loop);
- :mod:`.lag`: :class:`LagMonitor`, the warning when publishing falls behind the clock;
- :mod:`.status`: the status line on a terminal (:func:`render_status`, :class:`StatusLine`);
- :mod:`.keyboard`: the keyboard controls (:class:`KeyParser`, :class:`KeyboardControls`);
- :mod:`.defaults`: the defaults its command line shows;
- :mod:`.node`: :class:`TracePlayer`, the rclpy node (publishers, /clock, services), and
  :func:`main` (``python -m arm_rostools.play --ros-args -p bag:=BAG``).

All but :mod:`.node` are ROS-free. The node's names are imported on first use (module
``__getattr__``), so that importing the core, e.g. a source loader importing :mod:`.source`,
does not import rclpy. Behaviour and options: ``docs/rostools/player.md``.
"""

from __future__ import annotations

from typing import Any

from .clock import NS_PER_S, PlaybackClock
from .defaults import (
    DEFAULT_CLOCK_HZ,
    DEFAULT_LAG_WARNING_S,
    DEFAULT_NODE_NAME,
    DEFAULT_STATUS_HZ,
)
from .keyboard import BINDINGS, KeyboardControls, KeyParser
from .lag import LAG_WARNING_INTERVAL_S, LagMonitor
from .playback import JitterStats, Playback, PlayOptions, StepRequest, jitter_stats
from .source import (
    SOURCE_LOADERS_GROUP,
    PlayMessage,
    PlaySource,
    TopicInfo,
    check_topics,
    load_source,
    source_loader,
)
from .status import PlayerStatus, StatusLine, render_status
from .timer import DEFAULT_SPIN_US, SpinTimer, reduce_timer_slack

#: Names of :mod:`.node` (imports rclpy), resolved by :func:`__getattr__`.
_NODE_NAMES = ("PUBLISH_RETRY_LIMIT_S", "SWITCH_INTERVAL_S", "PlayerError",
               "SubscriberWaitTimeout", "TracePlayer", "main", "run_player")

__all__ = ["BINDINGS", "DEFAULT_CLOCK_HZ", "DEFAULT_LAG_WARNING_S", "DEFAULT_NODE_NAME",
           "DEFAULT_SPIN_US", "DEFAULT_STATUS_HZ", "LAG_WARNING_INTERVAL_S", "NS_PER_S",
           "SOURCE_LOADERS_GROUP", "JitterStats", "KeyParser", "KeyboardControls", "LagMonitor",
           "PlayMessage", "PlayOptions", "PlaySource", "Playback", "PlaybackClock",
           "PlayerStatus", "SpinTimer", "StatusLine", "StepRequest", "TopicInfo",
           "check_topics", "jitter_stats", "load_source", "reduce_timer_slack",
           "render_status", "source_loader", *_NODE_NAMES]


def __getattr__(name: str) -> Any:
    if name in _NODE_NAMES:
        from . import node
        return getattr(node, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
