"""Which discovered topics the recorder records, as ``ros2 bag record`` selects them. Pure.

A topic is recorded when it is not excluded and any of these holds:

- it is in the explicit list (names are made absolute: ``joint_states`` is ``/joint_states``);
- the ``regex`` matches the whole name (``re.fullmatch``, like rosbag2's ``--regex``);
- ``all_topics`` is on and the topic is not hidden (a name part starting with ``_``), unless
  ``include_hidden``.

``exclude_regex`` (also a whole-name match) wins over all three. Hidden topics only affect
``--all``: an explicit name or a regex that matches a hidden topic records it. This module
knows nothing of ROS, so the selection is tested without a graph; the node
(:mod:`.node`) asks :meth:`TopicFilter.selects` for every topic it discovers.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from typing import Iterable

from ..errors import ParameterError
from ..names import is_hidden, qualify

__all__ = ["TopicFilter", "TopicSelectionError", "is_hidden", "qualify"]


class TopicSelectionError(ParameterError):
    """Nothing selected, or an invalid regular expression (one line)."""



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
               include_hidden: bool = False) -> TopicFilter:
        """The filter of the recorder's arguments.

        Raises :class:`TopicSelectionError` when nothing can be selected (no topics, no regex,
        no ``all_topics``) or a regular expression is invalid.
        """
        names = tuple(qualify(t) for t in topics)
        if not names and not regex and not all_topics:
            raise TopicSelectionError("nothing to record: give topics, --regex or --all")
        try:
            pattern = re.compile(regex) if regex else None
            exclude = re.compile(exclude_regex) if exclude_regex else None
        except re.error as exc:
            raise TopicSelectionError(f"invalid topic regex: {exc}") from None
        return cls(names, pattern, exclude, bool(all_topics), bool(include_hidden))

    def selects(self, topic: str) -> bool:
        """Whether ``topic`` (an absolute name from the graph) is recorded."""
        if self.exclude is not None and self.exclude.fullmatch(topic):
            return False
        if topic in self.topics:
            return True
        if self.regex is not None and self.regex.fullmatch(topic):
            return True
        if self.all_topics:
            return self.include_hidden or not is_hidden(topic)
        return False
