"""`arm interface show TYPE`: a message, service or action definition, like
``ros2 interface show``::

    arm interface show sensor_msgs/msg/JointState
    arm interface show std_srvs/srv/Trigger --no-comments
    echo trajectory_msgs/msg/JointTrajectory | arm interface show -

No ROS graph: the definitions are the installed interface files. An unknown or malformed type
is one line ``arm: error: ...`` (exit 2). Format: ``docs/rostools/inspect.md``.
"""

from __future__ import annotations

import argparse
import sys

from ..errors import InspectError


def register(subparsers) -> None:
    """Add `interface` (show) to ``subparsers``."""
    interface = subparsers.add_parser(
        "interface", help="show message, service and action definitions",
        description="Show interface definitions, like `ros2 interface`.")
    isub = interface.add_subparsers(dest="interface_command", required=True, metavar="VERB",
                                    parser_class=type(interface))
    show = isub.add_parser("show", help="print an interface definition",
                           description="Print the definition of TYPE, each field's message "
                                       "type expanded below it, one tab deeper.")
    show.add_argument("type", metavar="TYPE",
                      help="e.g. sensor_msgs/msg/JointState or std_srvs/srv/Trigger; '-' reads "
                           "it from standard input")
    comments = show.add_mutually_exclusive_group()
    comments.add_argument("--all-comments", action="store_true",
                          help="also show the comments of the nested definitions")
    comments.add_argument("--no-comments", action="store_true",
                          help="show no comments or blank lines")
    show.set_defaults(func=cmd_interface_show)


def cmd_interface_show(args: argparse.Namespace) -> int:
    from ..inspect.interface import show_interface

    type_name = sys.stdin.readline().strip() if args.type == "-" else args.type
    if not type_name:
        raise InspectError("no interface type given (standard input was empty)")
    sys.stdout.write(show_interface(type_name, comments=not args.no_comments,
                                    nested_comments=args.all_comments))
    return 0
