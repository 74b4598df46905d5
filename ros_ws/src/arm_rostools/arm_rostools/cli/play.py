"""`arm play BAG_OR_CSV`: play a bag (directory or bare .mcap) or a collective log like
``ros2 bag play`` (Jazzy). The node is :mod:`arm_rostools.play.node`; every option is described
in ``docs/rostools/player.md``.

The input is read and checked before ROS starts: a missing or corrupt bag, a bad CSV or an
unknown ``--topics`` name raises the bag library's ``BagError`` or an ``ArmBringupError`` (one
line naming the file or topic and the problem; ``arm`` prints it and exits 2). Exit code 1:
``--wait-for-subscribers`` timed out or playback failed; 0: played, or stopped by
SIGINT/SIGTERM.
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

# the defaults, not the node: building the parser does not import rclpy
from ..play.defaults import (
    DEFAULT_CLOCK_HZ,
    DEFAULT_LAG_WARNING_S,
    DEFAULT_NODE_NAME,
    DEFAULT_STATUS_HZ,
)
from . import args as argtypes


def _non_negative_hz(text: str) -> float:
    """A frequency >= 0 [Hz] (0: off), worded as :mod:`.args`' numbers."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None
    if not (math.isfinite(value) and value >= 0):
        raise argparse.ArgumentTypeError(f"must be a non-negative number, got {text!r}")
    return value


def register(subparsers) -> None:
    """Add ``play`` to an argparse sub-parsers object."""
    p = subparsers.add_parser(
        "play", help="play a bag or a collective log (like `ros2 bag play`)",
        description="Publish the recorded messages of a bag directory, a bare .mcap file or a "
                    "collective-lever CSV log (imported on the fly) in log-time order with the "
                    "recorded QoS, like `ros2 bag play`. Services /player/pause, "
                    "/player/resume, /player/toggle_paused, /player/is_paused, "
                    "/player/play_next, /player/stop (std_srvs/Trigger); the playback rate is "
                    "the dynamic parameter 'rate'. In a terminal: a status line, and the keys "
                    "SPACE (pause/resume), RIGHT (play next while paused), UP/DOWN (rate "
                    "+/-10 %).")
    p.add_argument("input", metavar="BAG_OR_CSV", type=Path,
                   help="bag directory, bare .mcap file, or .csv collective log")
    p.add_argument("-r", "--rate", type=argtypes.positive_float, default=1.0, metavar="R",
                   help="playback rate (> 0, default 1)")
    p.add_argument("-l", "--loop", action="store_true",
                   help="play again from the start at the end, until stopped")
    p.add_argument("--clock", type=argtypes.positive_float, nargs="?", const=DEFAULT_CLOCK_HZ,
                   default=0.0, metavar="HZ",
                   help=f"publish /clock at HZ (default {DEFAULT_CLOCK_HZ:g} when given "
                        "without a value)")
    p.add_argument("--clock-topics-all", action="store_true",
                   help="publish /clock with each message's log time before every message")
    p.add_argument("--start-offset", type=argtypes.seconds, default=0.0, metavar="S",
                   help="start S seconds after the bag start")
    p.add_argument("-d", "--delay", type=argtypes.seconds, default=0.0, metavar="S",
                   help="sleep S seconds before playing (each loop)")
    p.add_argument("--topics", nargs="+", default=[], metavar="T",
                   help="play only these topics (default: all)")
    p.add_argument("-p", "--start-paused", action="store_true", help="start paused")
    p.add_argument("--wait-for-subscribers", type=argtypes.non_negative_int, default=0, metavar="N",
                   help="wait until every played topic has N matched subscriptions")
    p.add_argument("--wait-timeout", type=argtypes.positive_float, default=30.0, metavar="S",
                   help="give up waiting for subscribers after S seconds (exit 1; default 30)")
    p.add_argument("--qos-reliable", action="store_true",
                   help="offer reliable QoS whatever was recorded")
    p.add_argument("--qos-depth", type=argtypes.non_negative_int, default=0, metavar="N",
                   help="offer keep-last N (default: the recorded depth, at least 10)")
    p.add_argument("--qos-keep-all", action="store_true", help="offer keep-all history")
    p.add_argument("--import-rate", type=argtypes.positive_float, default=1000.0, metavar="HZ",
                   help="resampling rate of a CSV log (default 1000)")
    p.add_argument("--lag-warning", type=argtypes.seconds, default=DEFAULT_LAG_WARNING_S,
                   metavar="S",
                   help="warn when publishing falls more than S seconds behind the clock "
                        f"(0: never; default {DEFAULT_LAG_WARNING_S:g})")
    p.add_argument("--status-hz", type=_non_negative_hz, default=DEFAULT_STATUS_HZ,
                   metavar="HZ",
                   help="redraw the status line on a terminal HZ times a second (0: no status "
                        f"line; default {DEFAULT_STATUS_HZ:g})")
    p.add_argument("--disable-keyboard-controls", action="store_true",
                   help="do not read keys from the terminal (as rosbag2's option)")
    p.add_argument("--node-name", default=DEFAULT_NODE_NAME,
                   help=f"node name (default {DEFAULT_NODE_NAME}); the services follow it")
    p.set_defaults(func=cmd_play)


def parameters_from_args(args: argparse.Namespace) -> dict:
    """The :class:`~arm_rostools.play.node.TracePlayer` parameters for parsed ``arm play`` args."""
    return {
        "bag": str(args.input), "rate": float(args.rate), "loop": bool(args.loop),
        "clock_publish_frequency": float(args.clock),
        "clock_publish_on_topic_publish": bool(args.clock_topics_all),
        "start_offset": float(args.start_offset), "delay": float(args.delay),
        "topics": list(args.topics), "start_paused": bool(args.start_paused),
        "wait_for_subscribers": int(args.wait_for_subscribers),
        "wait_for_subscribers_timeout": float(args.wait_timeout),
        "qos_reliable": bool(args.qos_reliable), "qos_depth": int(args.qos_depth),
        "qos_keep_all": bool(args.qos_keep_all), "import_rate_hz": float(args.import_rate),
        "lag_warning_threshold": float(args.lag_warning), "status_hz": float(args.status_hz),
        "disable_keyboard_controls": bool(args.disable_keyboard_controls),
    }


def cmd_play(args: argparse.Namespace) -> int:
    from rclpy.parameter import Parameter

    from ..play.node import run_player
    from ..play.source import load_source

    source = load_source(args.input, args.topics, args.import_rate)  # errors: one line, exit 2
    overrides = [Parameter(name, value=value)
                 for name, value in parameters_from_args(args).items()
                 if not (name == "topics" and not value)]
    return run_player({"node_name": args.node_name, "parameter_overrides": overrides},
                      args=[sys.argv[0] if sys.argv else "arm"], source=source)
