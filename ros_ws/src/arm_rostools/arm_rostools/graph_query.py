"""The one set of graph queries the tools share (as ros2cli's ``ros2topic/api``): which topics a
selection names, the topics and nodes a graph shows, the one type of a topic, the message class
of a type.

The recorder (:mod:`arm_rostools.record`), the Foxglove bridge (:mod:`arm_rostools.foxglove`)
and the inspection commands (:mod:`arm_rostools.inspect`) ask these questions of their rclpy
node; the functions take anything with the node's graph methods (:class:`Graph`), so they are
tested against a fake graph. Nothing here imports rclpy.

:class:`TopicFilter` is ``ros2 bag record``'s selection. A topic is selected when it is not
excluded and any of these holds:

- it is in the explicit list (names are made absolute: ``joint_states`` is ``/joint_states``);
- the ``regex`` matches the whole name (``re.fullmatch``, like rosbag2's ``--regex``);
- ``all_topics`` is on and the topic is not hidden (a name part starting with ``_``), unless
  ``include_hidden``.

``exclude_regex`` (also a whole-name match) wins over all three. Hidden topics only affect
``--all``: an explicit name or a regex that matches a hidden topic selects it.
"""

from __future__ import annotations

import re
from collections.abc import Container, Iterable, Sequence
from dataclasses import dataclass
from typing import Any, Protocol

from .errors import MessageTypeError, ParameterError, RosToolsError
from .msgtypes import message_class, split_type_name
from .names import is_hidden, qualify

__all__ = ["Graph", "TopicFilter", "TopicSelectionError", "TopicTypeError", "message_type",
           "node_names", "offered_type_hash", "publisher_type", "selected_topics", "single_type",
           "topic_names_and_types"]


class Graph(Protocol):
    """What the queries ask of a node (an ``rclpy.node.Node`` has all three)."""

    def get_topic_names_and_types(self) -> list[tuple[str, list[str]]]: ...

    def get_publishers_info_by_topic(self, topic_name: str) -> list[Any]: ...

    def get_node_names_and_namespaces(self) -> list[tuple[str, str]]: ...


class TopicSelectionError(ParameterError):
    """Nothing selected, or an invalid regular expression (one line)."""


class TopicTypeError(RosToolsError, LookupError):
    """A topic shows several types, so no one message class can take it (one line)."""


# --------------------------------------------------------------------------- selection

@dataclass(frozen=True)
class TopicFilter:
    """A topic selection; build it with :meth:`create` (checks and compiles the arguments)."""

    topics: tuple[str, ...] = ()
    regex: re.Pattern | None = None
    exclude: re.Pattern | None = None
    all_topics: bool = False
    include_hidden: bool = False

    @classmethod
    def create(cls, topics: Iterable[str] = (), regex: str | None = None,
               all_topics: bool = False, exclude_regex: str | None = None,
               include_hidden: bool = False, *, purpose: str = "record") -> TopicFilter:
        """The filter of a tool's arguments.

        Raises :class:`TopicSelectionError` when nothing can be selected (no topics, no regex,
        no ``all_topics``: "nothing to ``purpose``") or a regular expression is invalid.
        """
        names = tuple(qualify(t) for t in topics)
        if not names and not regex and not all_topics:
            raise TopicSelectionError(f"nothing to {purpose}: give topics, --regex or --all")
        try:
            pattern = re.compile(regex) if regex else None
            exclude = re.compile(exclude_regex) if exclude_regex else None
        except re.error as exc:
            raise TopicSelectionError(f"invalid topic regex: {exc}") from None
        return cls(names, pattern, exclude, bool(all_topics), bool(include_hidden))

    def selects(self, topic: str) -> bool:
        """Whether ``topic`` (an absolute name from the graph) is selected."""
        if self.exclude is not None and self.exclude.fullmatch(topic):
            return False
        if topic in self.topics:
            return True
        if self.regex is not None and self.regex.fullmatch(topic):
            return True
        if self.all_topics:
            return self.include_hidden or not is_hidden(topic)
        return False


# --------------------------------------------------------------------------- the graph

def selected_topics(graph: Graph, selection: TopicFilter,
                    skip: Container[str] = ()) -> list[tuple[str, list[str]]]:
    """``(topic, types)`` of every topic the graph shows that ``selection`` selects and that
    is not in ``skip`` (what a tool already serves), in the graph's order: one discovery
    pass."""
    return [(topic, list(types)) for topic, types in graph.get_topic_names_and_types()
            if topic not in skip and selection.selects(topic)]


def topic_names_and_types(graph: Graph, *,
                          include_hidden: bool = False) -> list[tuple[str, list[str]]]:
    """Every topic the graph shows with its types, both sorted (``ros2 topic list -t``);
    hidden topics only with ``include_hidden``."""
    return sorted((name, sorted(types)) for name, types in graph.get_topic_names_and_types()
                  if include_hidden or not is_hidden(name))


def node_names(graph: Graph, *, include_hidden: bool = False,
               own: tuple[str, str] | None = None) -> list[str]:
    """The full names of the graph's nodes, sorted (``ros2 node list``); a hidden node (name
    starting with ``_``) only with ``include_hidden``, and never ``own`` (the asking node's
    ``(name, namespace)``)."""
    names = []
    for name, namespace in graph.get_node_names_and_namespaces():
        if (name, namespace) == own or (not include_hidden and name.startswith("_")):
            continue
        names.append(namespace + ("" if namespace.endswith("/") else "/") + name)
    return sorted(names)


def single_type(topic: str, types: Sequence[str]) -> str:
    """The one type of ``topic`` given the types the graph shows for it; a topic with several
    (or, transiently, none) is a :class:`TopicTypeError`: no one subscription can take it."""
    if len(types) != 1:
        what = f"several types {sorted(types)}" if types else "no type yet"
        raise TopicTypeError(f"topic '{topic}' has {what}")
    return types[0]


def publisher_type(topic: str, publishers: Sequence[Any]) -> str:
    """The one type ``publishers`` (``TopicEndpointInfo``) offer on ``topic``
    (:func:`single_type` of their types)."""
    return single_type(topic, sorted({p.topic_type for p in publishers}))


def offered_type_hash(publishers: Sequence[Any]) -> str | None:
    """The first RIHS type hash the publishers offer (what a bag stores per topic); None when
    none has one (a publisher of a distribution before Iron)."""
    for publisher in publishers:
        text = str(publisher.topic_type_hash)
        if text.startswith("RIHS"):
            return text
    return None


def message_type(type_name: str, *, messages_only: bool = False) -> type:
    """The message class of a topic type (:func:`arm_rostools.msgtypes.message_class`).
    ``messages_only``: refuse anything but ``pkg/msg/Type`` (e.g. service event topics, which
    rosbag2 records only with ``--services``). Raises :class:`MessageTypeError`."""
    if messages_only and split_type_name(type_name)[1] != "msg":
        raise MessageTypeError(f"'{type_name}' is not a message type")
    return message_class(type_name)
