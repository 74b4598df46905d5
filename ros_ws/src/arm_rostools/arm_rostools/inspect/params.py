"""``param list``, ``param get`` and ``param set`` through a node's standard parameter services
(``rcl_interfaces``), printing what ros2param (Jazzy) prints.

The node is looked up in the graph first (the daemon's when one runs, so a node that is not
there is an error within a second); its parameter services are then called by the daemon's
node, or this command's own without one, which waits for them at most ``timeout`` s (ros2
waits 5 s). A value to set is YAML, as
``ros2 param set`` reads it (``2.0`` a double, ``2`` an integer, ``[1, 2]`` an integer array,
``true`` a boolean, anything else a string).
"""

from __future__ import annotations

import re
import sys
import time
from typing import Any, TextIO

from ..errors import InspectError
from ..names import qualify
from .commands import write
from .probe import DEFAULT_SPIN_TIME
from .session import GraphSession

#: How long the parameter services of a node may take to appear [s] (ros2param's wait).
DEFAULT_PARAM_TIMEOUT = 5.0
#: How long a node the daemon does not show may take to appear [s] (ros2param's --timeout).
NODE_WAIT_WITH_DAEMON = 1.0

#: ros2param's type names (``--param-type``) and ``param get`` labels, by ParameterType value.
TYPE_NAMES = {1: "boolean", 2: "integer", 3: "double", 4: "string", 5: "byte array",
              6: "boolean array", 7: "integer array", 8: "double array", 9: "string array",
              0: "not set"}
_GET = {1: ("Boolean value is:", "bool_value"), 2: ("Integer value is:", "integer_value"),
        3: ("Double value is:", "double_value"), 4: ("String value is:", "string_value"),
        5: ("Byte values are:", "byte_array_value"),
        6: ("Boolean values are:", "bool_array_value"),
        7: ("Integer values are:", "integer_array_value"),
        8: ("Double values are:", "double_array_value"),
        9: ("String values are:", "string_array_value")}


def _value_of(pvalue: Any) -> Any:
    """A ParameterValue's value as ros2param prints it (arrays as lists)."""
    value = getattr(pvalue, _GET[pvalue.type][1])
    return value.tolist() if hasattr(value, "tolist") else value


def format_get(pvalue: Any, *, hide_type: bool = False) -> str:
    """``param get``'s line for a ``rcl_interfaces/msg/ParameterValue``."""
    if pvalue.type == 0:
        return "None\n" if hide_type else "Parameter not set.\n"
    if pvalue.type not in _GET:
        raise InspectError(f"unknown parameter type '{pvalue.type}'")
    value = _value_of(pvalue)
    return f"{value}\n" if hide_type else f"{_GET[pvalue.type][0]} {value}\n"


class _Parameters:
    """The parameter services of the nodes of a session's graph."""

    def __init__(self, graph: GraphSession, timeout: float) -> None:
        self.graph = graph
        self.timeout = float(timeout)

    def node(self, node: str, include_hidden: bool = False) -> str:
        """The full name of ``node``, which must be in the graph: waited for up to
        ``timeout`` s by a probe, 1 s with the daemon (its view is current, and ros2param
        waits 1 s). A hidden node only with ``include_hidden``."""
        full = qualify(node)
        wait = min(self.timeout, NODE_WAIT_WITH_DAEMON) if self.graph.source == "daemon" \
            else self.timeout
        deadline = time.monotonic() + wait
        while full not in self.graph.nodes(include_hidden=include_hidden):
            if time.monotonic() >= deadline:
                raise InspectError(f"node '{full}' not found in ROS domain "
                                   f"{self.graph.domain_id}")
            if self.graph.source == "daemon":
                time.sleep(0.05)
            else:
                self.graph.probe.executor.spin_once(timeout_sec=0.05)
        return full

    def call(self, node: str, service: str, srv: type, request: Any, *,
             required: bool = True) -> Any:
        """The response of ``node``'s parameter service ``service`` (class ``srv``, e.g.
        ``get_parameters``) to ``request``; None if the service does not appear within
        ``timeout`` s and not ``required`` (else :class:`InspectError`, ros2param's line)."""
        response = self.graph.call_service(f"{node.rstrip('/')}/{service}", srv, request,
                                           self.timeout)
        if response is None and required:
            raise InspectError(f"wait for service timed out waiting for parameter services "
                               f"for node {node} ({self.timeout:g} s)")
        return response


def param_list(node: str | None = None, *, domain_id: int | None = None,
               regex: str | None = None, prefixes: list[str] | None = None,
               param_type: bool = False, include_hidden_nodes: bool = False,
               timeout: float = DEFAULT_PARAM_TIMEOUT, spin_time: float = DEFAULT_SPIN_TIME,
               daemon: bool = False, out: TextIO | None = None) -> dict[str, list[str]]:
    """Print the parameter names of ``node``, or of every node under its name (``ros2 param
    list``); return them by node. ``regex``: only names it matches (``re.match``)."""
    from rcl_interfaces.srv import DescribeParameters, ListParameters

    try:
        pattern = re.compile(regex) if regex is not None else None
    except re.error as exc:
        raise InspectError(f"invalid --filter regex: {exc}") from None
    found: dict[str, list[str]] = {}
    text = ""
    with GraphSession(domain_id, spin_time=spin_time, daemon=daemon) as graph:
        params = _Parameters(graph, timeout)
        if node:
            nodes = [params.node(node, include_hidden_nodes)]
        else:
            nodes = graph.settle(lambda: graph.nodes(include_hidden=include_hidden_nodes))
        # a node the settled graph shows without parameter services is not waited for
        services = dict(graph.call("get_service_names_and_types"))
        for n in sorted(nodes):
            response = None
            if f"{n.rstrip('/')}/list_parameters" in services:
                response = params.call(n, "list_parameters", ListParameters,
                                       ListParameters.Request(prefixes=list(prefixes or [])),
                                       required=False)
            if response is None:
                text += f"Wait for service timed out waiting for parameter services for node {n}\n"
                continue
            names = sorted(response.result.names)
            if pattern is not None:
                names = [p for p in names if pattern.match(p)]
            found[n] = names
            if not node and names:
                text += f"{n}:\n"
            types = {}
            if param_type and names:
                described = params.call(n, "describe_parameters", DescribeParameters,
                                        DescribeParameters.Request(names=names))
                types = {d.name: TYPE_NAMES.get(d.type, str(d.type))
                         for d in described.descriptors}
            text += "".join(f"  {p} (type: {types[p]})\n" if param_type else f"  {p}\n"
                            for p in names)
    write(out, text)
    return found


def param_get(node: str, name: str, *, domain_id: int | None = None, hide_type: bool = False,
              include_hidden_nodes: bool = False, timeout: float = DEFAULT_PARAM_TIMEOUT,
              daemon: bool = False, out: TextIO | None = None) -> Any:
    """Print the value of parameter ``name`` of ``node`` (``ros2 param get``: ``Double value
    is: 2.0``); return its ``rcl_interfaces/msg/ParameterValue``."""
    from rcl_interfaces.srv import GetParameters

    with GraphSession(domain_id, daemon=daemon) as graph:
        params = _Parameters(graph, timeout)
        full = params.node(node, include_hidden_nodes)
        response = params.call(full, "get_parameters", GetParameters,
                               GetParameters.Request(names=[name]))
    if not response.values:
        raise InspectError(f"parameter '{name}' not set on node '{full}'")
    value = response.values[0]
    write(out, format_get(value, hide_type=hide_type))
    return value


def param_set(node: str, name: str, value: str, *, domain_id: int | None = None,
              include_hidden_nodes: bool = False, timeout: float = DEFAULT_PARAM_TIMEOUT,
              daemon: bool = False, out: TextIO | None = None,
              err: TextIO | None = None) -> bool:
    """Set parameter ``name`` of ``node`` to the YAML ``value`` (``ros2 param set``); print
    ``Set parameter successful`` or, on stderr, ``Setting parameter failed: REASON``; return
    whether the node accepted it."""
    from rcl_interfaces.msg import Parameter
    from rcl_interfaces.srv import SetParameters
    from rclpy.parameter import get_parameter_value

    parameter = Parameter(name=name, value=get_parameter_value(string_value=value))
    with GraphSession(domain_id, daemon=daemon) as graph:
        params = _Parameters(graph, timeout)
        full = params.node(node, include_hidden_nodes)
        response = params.call(full, "set_parameters", SetParameters,
                               SetParameters.Request(parameters=[parameter]))
    result = response.results[0]
    reason = f": {result.reason}" if result.reason else ""
    if result.successful:
        write(out, f"Set parameter successful{reason}\n")
    else:
        write(err or sys.stderr, f"Setting parameter failed{reason}\n")
    return bool(result.successful)
