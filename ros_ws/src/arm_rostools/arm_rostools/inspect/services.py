"""``service list`` and ``service call``, printing what ros2cli (Jazzy) prints.

``call`` fills the request from YAML (:mod:`.values`), waits for the server (at most
``timeout`` s, where ros2 waits for ever: a mistyped name is an error, not a hang), and prints
``requester: making request: <request repr>`` and ``response:`` with the response's repr.
A service the graph shows with another type is an error at once (ros2 would wait for ever).
"""

from __future__ import annotations

import time
from typing import Any, TextIO

from ..errors import InspectError
from ..names import is_hidden
from .commands import write
from .probe import DEFAULT_SPIN_TIME, full_name
from .session import GraphSession
from .values import fill_message, interface_class, parse_values

#: How long `service call` waits for the server to appear, and then for its response [s].
DEFAULT_SERVICE_TIMEOUT = 10.0


def service_list(*, domain_id: int | None = None, show_types: bool = False,
                 count: bool = False, include_hidden: bool = False,
                 spin_time: float = DEFAULT_SPIN_TIME, daemon: bool = False,
                 out: TextIO | None = None) -> list[tuple[str, list[str]]]:
    """Print the services of the domain (``ros2 service list [-t] [-c]``); return them."""
    with GraphSession(domain_id, spin_time=spin_time, daemon=daemon) as graph:
        services = graph.settle(lambda: sorted(
            (n, sorted(t)) for n, t in graph.call("get_service_names_and_types")
            if include_hidden or not is_hidden(n)))
    if count:
        write(out, f"{len(services)}\n")
    else:
        write(out, "".join((f"{n} [{', '.join(t)}]" if show_types else n) + "\n"
                           for n, t in services))
    return services


def service_call(service: str, type_name: str, values: str = "{}", *,
                 domain_id: int | None = None, rate: float | None = None,
                 timeout: float = DEFAULT_SERVICE_TIMEOUT, daemon: bool = False,
                 out: TextIO | None = None) -> list[Any]:
    """Call ``service`` of ``type_name`` with the request filled from the YAML ``values``
    (``ros2 service call``), once, or at ``rate`` Hz until Ctrl-C; return the responses.

    :class:`InspectError` if the type or the values are bad, the graph shows the service with
    another type, or no server answers within ``timeout`` s.
    """
    if rate is not None and rate <= 0:
        raise InspectError(f"rate must be greater than zero, got {rate}")
    cls = interface_class(type_name, "srv")
    request = cls.Request()
    fill_message(request, parse_values(values))
    wanted = "/".join(_full_type(type_name))
    responses: list[Any] = []
    with GraphSession(domain_id, daemon=daemon, spawn=False) as graph:
        name = full_name(service, what="service")

        def check_type() -> None:
            types = dict(graph.call("get_service_names_and_types")).get(name)
            if types and wanted not in types:
                raise InspectError(f"service '{name}' has type {', '.join(types)}, not "
                                   f"{wanted}")

        def waiting() -> None:
            write(out, "waiting for service to become available...\n")

        # ros2 checks for the server and waits for it before the first call only
        on_wait, check = waiting, check_type
        try:
            while True:
                last = time.monotonic()
                response = graph.call_service(name, cls, request, timeout, on_wait=on_wait,
                                              check=check)
                on_wait = check = None
                if response is None:
                    raise InspectError(f"service '{name}' not available in ROS domain "
                                       f"{graph.domain_id} within {timeout:g} s (is the name "
                                       "right, and ROS_DOMAIN_ID the graph's?)")
                write(out, f"requester: making request: {request!r}\n\n")
                write(out, f"response:\n{response!r}\n\n")
                responses.append(response)
                if rate is None:
                    break
                pause = last + 1.0 / rate - time.monotonic()
                if pause > 0:
                    time.sleep(pause)
        except KeyboardInterrupt:
            pass
    return responses


def _full_type(type_name: str) -> list[str]:
    parts = type_name.split("/")
    return [parts[0], "srv", parts[1]] if len(parts) == 2 else parts
