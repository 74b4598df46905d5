"""`arm daemon start|stop|status`: the discovery daemon of the ROS domain, like ``ros2 daemon``.

The first inspection command in a domain (`arm topic list`, `arm node info`, ...) starts the
daemon itself; these verbs are for starting it ahead of time, stopping it and seeing what it
did::

    ROS_DOMAIN_ID=37 arm daemon status
    ROS_DOMAIN_ID=37 arm daemon stop

The daemon process's own command line (``python -m arm_rostools.daemon``) is
:func:`daemon_process_main`. Design: ``docs/rostools/inspect.md``.
"""

from __future__ import annotations

import argparse
import sys

from .. import daemon as dm
from . import args as argtypes


def _domain() -> int:
    from ..inspect.probe import domain_from_env

    return domain_from_env()


def register(subparsers) -> None:
    """Add `daemon` (start, stop, status) to ``subparsers``."""
    daemon = subparsers.add_parser(
        "daemon", help="the discovery daemon of the domain ($ROS_DOMAIN_ID)",
        description="Start, stop or check the discovery daemon of the ROS domain given by "
                    "ROS_DOMAIN_ID, like `ros2 daemon`: a hidden node that stays in the graph "
                    "so inspection commands answer without waiting for discovery.")
    dsub = daemon.add_subparsers(dest="daemon_command", required=True, metavar="VERB",
                                 parser_class=type(daemon))
    start = dsub.add_parser("start", help="start the daemon if it is not running",
                            description="Start the daemon and wait until it answers.")
    _add_idle_timeout(start)
    start.set_defaults(func=cmd_daemon_start)
    stop = dsub.add_parser("stop", help="stop the daemon if it is running",
                           description="Stop the daemon and wait until it has left.")
    stop.set_defaults(func=cmd_daemon_stop)
    status = dsub.add_parser("status", help="print whether the daemon runs, and what it did",
                             description="Print whether the daemon is running; if it is, its "
                                         "pid, node, uptime and queries answered.")
    status.set_defaults(func=cmd_daemon_status)


def _add_idle_timeout(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--idle-timeout", type=argtypes.positive_float,
                        default=dm.DEFAULT_IDLE_TIMEOUT, metavar="S",
                        help=f"exit after S seconds without a query (default "
                             f"{dm.DEFAULT_IDLE_TIMEOUT:g}, as ros2's daemon)")


def cmd_daemon_start(args: argparse.Namespace) -> int:
    if dm.start_daemon(_domain(), args.idle_timeout):
        print("The daemon has been started")
    else:
        print("The daemon is already running")
    return 0


def cmd_daemon_stop(args: argparse.Namespace) -> int:
    print("The daemon has been stopped" if dm.stop_daemon(_domain())
          else "The daemon is not running")
    return 0


def cmd_daemon_status(args: argparse.Namespace) -> int:
    status = dm.daemon_status(_domain())
    sys.stdout.write(status.format() if status is not None else "The daemon is not running\n")
    return 0


def daemon_process_main(argv: list[str] | None = None) -> int:
    """``python -m arm_rostools.daemon --domain-id N [--idle-timeout S]``: serve the domain
    until stopped, idle or signalled."""
    parser = argparse.ArgumentParser(prog="python -m arm_rostools.daemon",
                                     description="The discovery daemon of one ROS domain.")
    parser.add_argument("--domain-id", type=argtypes.domain_id, required=True, metavar="N")
    _add_idle_timeout(parser)
    args = parser.parse_args(argv)
    from ..daemon.server import run_daemon

    return run_daemon(args.domain_id, args.idle_timeout)
