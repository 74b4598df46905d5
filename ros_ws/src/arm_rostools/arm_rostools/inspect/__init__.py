"""Topic and node inspection: what ``ros2 topic list/echo/hz`` and ``ros2 node list`` print.

For users without a ROS install (ros2cli is not available as wheels). Split as ros2cli's
verbs are: :mod:`.commands` (the four commands), :mod:`.probe` (joining a domain),
:mod:`.echo` (message YAML, field selection), :mod:`.hz` (rate statistics). Output formats and
the deliberate differences from ros2cli: ``docs/rostools/inspect.md``.
"""

from __future__ import annotations

from ..names import is_hidden
from .commands import DEFAULT_TOPIC_TIMEOUT, node_list, topic_echo, topic_hz, topic_list
from .echo import (
                   DEFAULT_TRUNCATE_LENGTH,
                   check_field,
                   format_echo,
                   message_to_ordereddict,
                   message_to_yaml,
                   parse_field,
                   select_field,
)
from .hz import DEFAULT_WINDOW_SIZE, HzReport, HzStats
from .probe import DEFAULT_SPIN_TIME, GraphProbe, domain_from_env

__all__ = ["GraphProbe", "topic_list", "node_list", "topic_echo", "topic_hz",
           "message_to_ordereddict", "message_to_yaml", "format_echo", "select_field",
           "parse_field", "check_field", "HzStats", "HzReport", "is_hidden",
           "domain_from_env", "DEFAULT_TRUNCATE_LENGTH", "DEFAULT_WINDOW_SIZE",
           "DEFAULT_SPIN_TIME", "DEFAULT_TOPIC_TIMEOUT"]
