"""Graph inspection: what ``ros2 topic``, ``ros2 node``, ``ros2 service``, ``ros2 param`` and
``ros2 interface show`` print.

For users without a ROS install (ros2cli is not available as wheels). Split as ros2cli's
verbs are: :mod:`.commands` (topic list/echo/hz, node list), :mod:`.topics` (topic info, bw,
pub), :mod:`.nodes` (node info), :mod:`.services` (service list, call), :mod:`.params` (param
list, get, set), :mod:`.interface` (interface show); :mod:`.session` (where the graph comes
from: the discovery daemon, :mod:`arm_rostools.daemon`, or :mod:`.probe`, joining a domain),
:mod:`.echo` (message YAML, field selection), :mod:`.hz` and :mod:`.bw` (rate and bandwidth
statistics), :mod:`.values` (messages from YAML). Output formats and the deliberate
differences from ros2cli: ``docs/rostools/inspect.md``.
"""

from __future__ import annotations

from ..names import is_hidden
from .bw import DEFAULT_BW_WINDOW, BwReport, BwStats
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
from .interface import show_interface
from .nodes import node_info
from .params import DEFAULT_PARAM_TIMEOUT, format_get, param_get, param_list, param_set
from .probe import DEFAULT_SPIN_TIME, GraphProbe, domain_from_env
from .services import DEFAULT_SERVICE_TIMEOUT, service_call, service_list
from .session import GraphSession
from .topics import DEFAULT_KEEP_ALIVE, PubQoS, TopicInfo, topic_bw, topic_info, topic_pub
from .values import fill_message, interface_class, parse_values

__all__ = ["GraphProbe", "GraphSession", "topic_list", "node_list", "topic_echo", "topic_hz",
           "topic_info", "topic_bw", "topic_pub", "node_info", "service_list", "service_call",
           "param_list", "param_get", "param_set", "show_interface", "format_get",
           "message_to_ordereddict", "message_to_yaml", "format_echo", "select_field",
           "parse_field", "check_field", "fill_message", "parse_values", "interface_class",
           "HzStats", "HzReport", "BwStats", "BwReport", "TopicInfo", "PubQoS", "is_hidden",
           "domain_from_env", "DEFAULT_TRUNCATE_LENGTH", "DEFAULT_WINDOW_SIZE",
           "DEFAULT_BW_WINDOW", "DEFAULT_SPIN_TIME", "DEFAULT_TOPIC_TIMEOUT",
           "DEFAULT_SERVICE_TIMEOUT", "DEFAULT_PARAM_TIMEOUT", "DEFAULT_KEEP_ALIVE"]
