"""`arm param list|get|set`: the parameters of the nodes of a running graph, like
``ros2 param``, through each node's standard parameter services::

    ROS_DOMAIN_ID=37 arm param list /player
    ROS_DOMAIN_ID=37 arm param get /player rate
    ROS_DOMAIN_ID=37 arm param set /player rate 2.0

VALUE is YAML (``2.0`` a double, ``2`` an integer, ``true`` a boolean, ``[1, 2]`` an array).
A node not in the graph is one line ``arm: error: ...`` (exit 2); a value the node refuses is
printed as ros2 prints it (``Setting parameter failed: ...`` on stderr) and exits 1. Output
formats: ``docs/rostools/inspect.md``.
"""

from __future__ import annotations

import argparse

from .. import inspect as it
from . import args as argtypes


def register(subparsers) -> None:
    """Add `param` (list, get, set) to ``subparsers``."""
    param = subparsers.add_parser(
        "param", help="list, get and set node parameters (domain: $ROS_DOMAIN_ID)",
        description="List, get and set the parameters of the nodes of the ROS domain given by "
                    "ROS_DOMAIN_ID, like `ros2 param`.")
    psub = param.add_subparsers(dest="param_command", required=True, metavar="VERB",
                                parser_class=type(param))
    ls = psub.add_parser("list", help="list parameter names",
                         description="Print the parameter names of NODE, or of every node.")
    ls.add_argument("node", metavar="NODE", nargs="?", default=None,
                    help="node name, e.g. /player (default: every node)")
    ls.add_argument("--filter", default=None, metavar="REGEX",
                    help="only names the regular expression matches (at their start)")
    ls.add_argument("--param-prefixes", nargs="+", default=[], metavar="PREFIX",
                    help="only parameters with these prefixes")
    ls.add_argument("--param-type", action="store_true", help="also print each type")
    _add_common(ls)
    argtypes.add_spin_time(ls, it.DEFAULT_SPIN_TIME)
    ls.set_defaults(func=cmd_param_list)

    get = psub.add_parser("get", help="print a parameter's value",
                          description="Print the value of parameter NAME of NODE.")
    get.add_argument("node", metavar="NODE", help="node name, e.g. /player")
    get.add_argument("name", metavar="NAME", help="parameter name, e.g. rate")
    get.add_argument("--hide-type", action="store_true", help="print only the value")
    _add_common(get)
    get.set_defaults(func=cmd_param_get)

    set_ = psub.add_parser("set", help="set a parameter",
                           description="Set parameter NAME of NODE to VALUE (YAML).")
    set_.add_argument("node", metavar="NODE", help="node name, e.g. /player")
    set_.add_argument("name", metavar="NAME", help="parameter name, e.g. rate")
    set_.add_argument("value", metavar="VALUE", help="the value in YAML, e.g. 2.0")
    _add_common(set_)
    set_.set_defaults(func=cmd_param_set)


def _add_common(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--include-hidden-nodes", action="store_true",
                        help="also consider hidden nodes")
    parser.add_argument("--timeout", type=argtypes.positive_float,
                        default=it.DEFAULT_PARAM_TIMEOUT, metavar="S",
                        help=f"wait at most S seconds for a node and its parameter services "
                             f"(default {it.DEFAULT_PARAM_TIMEOUT:g})")
    argtypes.add_no_daemon(parser)


def cmd_param_list(args: argparse.Namespace) -> int:
    it.param_list(args.node, regex=args.filter, prefixes=args.param_prefixes,
                  param_type=args.param_type, include_hidden_nodes=args.include_hidden_nodes,
                  timeout=args.timeout, spin_time=args.spin_time, daemon=not args.no_daemon)
    return 0


def cmd_param_get(args: argparse.Namespace) -> int:
    it.param_get(args.node, args.name, hide_type=args.hide_type,
                 include_hidden_nodes=args.include_hidden_nodes, timeout=args.timeout,
                 daemon=not args.no_daemon)
    return 0


def cmd_param_set(args: argparse.Namespace) -> int:
    ok = it.param_set(args.node, args.name, args.value,
                      include_hidden_nodes=args.include_hidden_nodes, timeout=args.timeout,
                      daemon=not args.no_daemon)
    return 0 if ok else 1
