"""`arm node list|info`: the nodes of a running graph, like ``ros2 node``.

They join the ROS domain of ``ROS_DOMAIN_ID`` in the environment (the id `arm run` and
`arm launch` print) with localhost discovery::

    ROS_DOMAIN_ID=37 arm node list
    ROS_DOMAIN_ID=37 arm node info /player

Hidden nodes (a name starting with ``_``, such as the probe's own) are listed only with
``--all``. Both ask the domain's discovery daemon (:mod:`.daemon`). Output formats:
``docs/rostools/inspect.md``.
"""

from __future__ import annotations

import argparse

from .. import inspect as it
from . import args as argtypes


def register(subparsers) -> None:
    """Add `node` (list, info) to ``subparsers``."""
    node = subparsers.add_parser(
        "node", help="inspect nodes of a running graph (domain: $ROS_DOMAIN_ID)",
        description="Inspect the nodes of the ROS domain given by ROS_DOMAIN_ID, like "
                    "`ros2 node`.")
    nsub = node.add_subparsers(dest="node_command", required=True, metavar="VERB",
                               parser_class=type(node))
    nl = nsub.add_parser("list", help="list nodes", description="Print the node names.")
    nl.add_argument("-a", "--all", action="store_true", help="also list hidden nodes")
    nl.add_argument("-c", "--count-nodes", action="store_true", help="only print how many")
    argtypes.add_spin_time(nl, it.DEFAULT_SPIN_TIME)
    argtypes.add_no_daemon(nl)
    nl.set_defaults(func=cmd_node_list)
    ni = nsub.add_parser("info", help="print what a node subscribes, publishes, serves",
                         description="Print the subscribers, publishers, service servers and "
                                     "clients, action servers and clients of NODE.")
    ni.add_argument("node", metavar="NODE", help="node name, e.g. /player")
    ni.add_argument("--include-hidden", action="store_true",
                    help="also show hidden topics, services and actions")
    argtypes.add_spin_time(ni, it.DEFAULT_SPIN_TIME)
    argtypes.add_no_daemon(ni)
    ni.set_defaults(func=cmd_node_info)


def cmd_node_list(args: argparse.Namespace) -> int:
    """Print the node names of the domain (or their number with -c)."""
    it.node_list(count=args.count_nodes, include_hidden=args.all, spin_time=args.spin_time,
                 daemon=not args.no_daemon)
    return 0


def cmd_node_info(args: argparse.Namespace) -> int:
    it.node_info(args.node, include_hidden=args.include_hidden, spin_time=args.spin_time,
                 daemon=not args.no_daemon)
    return 0
