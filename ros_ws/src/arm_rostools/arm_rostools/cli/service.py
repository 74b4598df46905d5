"""`arm service list|call`: the services of a running graph, like ``ros2 service``::

    ROS_DOMAIN_ID=37 arm service list -t
    ROS_DOMAIN_ID=37 arm service call /player/pause std_srvs/srv/Trigger
    ROS_DOMAIN_ID=37 arm service call /player/set_parameters rcl_interfaces/srv/SetParameters \
        "{parameters: [{name: rate, value: {type: 3, double_value: 2.0}}]}"

`list` asks the domain's discovery daemon (:mod:`.daemon`). An unknown type, bad YAML, a
service the graph shows with another type or no server within ``--timeout`` seconds is one
line ``arm: error: ...`` (exit 2). Output formats: ``docs/rostools/inspect.md``.
"""

from __future__ import annotations

import argparse
import sys

from .. import inspect as it
from . import args as argtypes


def register(subparsers) -> None:
    """Add `service` (list, call) to ``subparsers``."""
    service = subparsers.add_parser(
        "service", help="list and call services of a running graph (domain: $ROS_DOMAIN_ID)",
        description="List and call the services of the ROS domain given by ROS_DOMAIN_ID, like "
                    "`ros2 service`.")
    ssub = service.add_subparsers(dest="service_command", required=True, metavar="VERB",
                                  parser_class=type(service))
    ls = ssub.add_parser("list", help="list services", description="Print the service names.")
    ls.add_argument("-t", "--show-types", action="store_true", help="also print the types")
    ls.add_argument("-c", "--count-services", action="store_true", help="only print how many")
    ls.add_argument("--include-hidden-services", action="store_true",
                    help="also list hidden services (a name component starting with _)")
    argtypes.add_spin_time(ls, it.DEFAULT_SPIN_TIME)
    argtypes.add_no_daemon(ls)
    ls.set_defaults(func=cmd_service_list)

    call = ssub.add_parser("call", help="call a service",
                           description="Call SERVICE of TYPE with a request filled from VALUES "
                                       "(YAML) and print the response.")
    call.add_argument("service", metavar="SERVICE", help="e.g. /player/pause")
    call.add_argument("service_type", metavar="TYPE", help="e.g. std_srvs/srv/Trigger")
    values = call.add_mutually_exclusive_group()
    values.add_argument("values", metavar="VALUES", nargs="?", default="{}",
                        help="the request's fields in YAML, e.g. '{a: 1, b: 2}' (default: all "
                             "defaults)")
    values.add_argument("--stdin", action="store_true", help="read VALUES from standard input")
    call.add_argument("-r", "--rate", type=argtypes.positive_float, default=None, metavar="N",
                      help="repeat the call at N Hz until Ctrl-C")
    call.add_argument("--timeout", type=argtypes.positive_float,
                      default=it.DEFAULT_SERVICE_TIMEOUT, metavar="S",
                      help=f"error if no server is seen, or none answers, within S seconds "
                           f"(default {it.DEFAULT_SERVICE_TIMEOUT:g})")
    argtypes.add_no_daemon(call)
    call.set_defaults(func=cmd_service_call)


def cmd_service_list(args: argparse.Namespace) -> int:
    it.service_list(show_types=args.show_types, count=args.count_services,
                    include_hidden=args.include_hidden_services, spin_time=args.spin_time,
                    daemon=not args.no_daemon)
    return 0


def cmd_service_call(args: argparse.Namespace) -> int:
    it.service_call(args.service, args.service_type,
                    sys.stdin.read() if args.stdin else args.values, rate=args.rate,
                    timeout=args.timeout, daemon=not args.no_daemon)
    return 0
