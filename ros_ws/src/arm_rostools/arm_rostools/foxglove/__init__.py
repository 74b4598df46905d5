"""The Foxglove bridge: ROS topics live over the Foxglove WebSocket protocol (``foxglove-sdk``).

- :mod:`.bridge`: :class:`FoxgloveBridge` (the WebSocket server, one ``cdr`` channel per topic
  with the bag writer's ``ros2msg`` schema), :class:`TopicSpec`, :func:`parse_topic_spec`; no
  rclpy;
- :mod:`.node`: :class:`BridgeNode` (the rclpy node: discovery, raw subscriptions while a
  client watches) and :func:`serve`, the library call behind ``arm foxglove`` and ``python -m
  arm_rostools.foxglove`` (their arguments: :mod:`arm_rostools.cli.foxglove`).

:func:`node_launch` is the :class:`arm_rostools.launch.NodeSpec` of a bridge as one more node of
a graph (``arm run --foxglove``). The node's names are imported on first use (module
``__getattr__``), so the rest imports without rclpy. Behaviour: ``docs/rostools/foxglove.md``.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from typing import Any

from .bridge import (
    DEFAULT_HOST,
    DEFAULT_NODE_NAME,
    DEFAULT_PORT,
    BridgeError,
    FoxgloveBridge,
    TopicSpec,
    channel_schema,
    check_port,
    parse_topic_spec,
)

#: Names of :mod:`.node` (imports rclpy), resolved by :func:`__getattr__`.
_NODE_NAMES = ("BridgeNode", "serve")

#: The module a graph runs (``python -m``).
MODULE = "arm_rostools.foxglove"

__all__ = ["BridgeError", "DEFAULT_HOST", "DEFAULT_NODE_NAME", "DEFAULT_PORT", "FoxgloveBridge",
           "MODULE", "TopicSpec", "channel_schema", "node_launch", "parse_topic_spec",
           *_NODE_NAMES]


def node_launch(topics: Mapping[str, str] | Iterable[tuple[str, str] | str] = (), *,
                port: int = DEFAULT_PORT, host: str = DEFAULT_HOST, all_topics: bool = False,
                on_exit: str = "ignore") -> dict[str, Any]:
    """``NodeSpec`` keyword arguments (all but ``name``) that start a bridge in a graph::

        NodeSpec("foxglove", **node_launch({t: PIPELINE.type_name(t) for t in topics}))

    Args:
        topics: ``{topic: type}``, ``(topic, type)`` pairs, or ``"TOPIC[:TYPE]"`` strings;
            typed topics are advertised before their publishers exist.
        port: TCP port of the WebSocket server (0: any free port, printed at start).
        host: Address to bind.
        all_topics: Also serve every other (non-hidden) topic the graph shows.
        on_exit: The graph's policy when the bridge exits (default ``"ignore"``: a live view
            that fails, e.g. its port is in use, must not stop the run; its one-line error
            still reaches the graph's output).

    Raises :class:`BridgeError` for a malformed topic or type (checked here, before any
    process starts).
    """
    items = topics.items() if isinstance(topics, Mapping) else topics
    specs = [parse_topic_spec(t if isinstance(t, str) else f"{t[0]}:{t[1]}") for t in items]
    check_port(port)
    args = [s.arg() for s in specs] + ["--port", str(port), "--host", str(host)]
    if all_topics:
        args.append("--all")
    return {"module": MODULE, "args": args, "on_exit": on_exit}


def __getattr__(name: str) -> Any:
    if name in _NODE_NAMES:
        from . import node
        return getattr(node, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
