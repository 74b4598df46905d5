"""Topic and node inspection: what ``ros2 topic list/echo/hz`` and ``ros2 node list`` print.

For users without a ROS install (ros2cli is not available as wheels). Every function joins a
ROS domain with its own rclpy context and a hidden node (``_arm_cli_<pid>``, left out of the
listings like ros2cli's own node): ``domain_id`` defaults to ``ROS_DOMAIN_ID`` from the
environment (0 if unset), discovery is localhost-only, as in every graph this project starts.

Output formats follow ros2cli (Jazzy):

- ``topic list``: sorted topic names; with ``-t`` ``/name [pkg/msg/Type]``; hidden topics (a
  name component starting with ``_``) only with ``--include-hidden-topics``.
- ``topic echo``: each message as YAML (``rosidl_runtime_py.message_to_yaml``: fields in .msg
  order, block style, sequences/strings longer than ``truncate_length`` = 128 cut with
  ``...``), then a line ``---``. ``--field a.b.c`` prints that field: a message as YAML, a
  scalar as Python prints it, each followed by ``---``. Deliberate differences from ros2cli: a
  sequence field is printed as a YAML list (ros2 prints Python's ``array('d', [...])``
  repr), and a numeric path component indexes a sequence (``position.0``).
- ``topic hz``: once per second of received messages
  ``average rate: R\\n\\tmin: Ts max: Ts std dev: Ts window: N`` computed as ros2 does (mean,
  min, max and population standard deviation of the intervals between receive times of the
  last ``window`` messages; rate = 1 / mean interval).
- ``node list``: sorted fully qualified node names.

The subscription QoS adapts to the publishers as ``ros2 topic echo`` does: reliable if every
publisher is reliable, transient local if every publisher is; keep last 100.
"""

from __future__ import annotations

import array
import dataclasses
import importlib
import math
import os
import sys
import time
from collections import OrderedDict
from typing import Any, Iterable, TextIO

import yaml

from .errors import InspectError, TopicNotFoundError

__all__ = ["GraphProbe", "topic_list", "node_list", "topic_echo", "topic_hz",
           "message_to_ordereddict", "message_to_yaml", "format_echo", "select_field",
           "parse_field", "HzStats", "HzReport", "is_hidden_name", "domain_from_env",
           "DEFAULT_TRUNCATE_LENGTH", "DEFAULT_WINDOW_SIZE", "DEFAULT_SPIN_TIME",
           "DEFAULT_TOPIC_TIMEOUT"]

DEFAULT_TRUNCATE_LENGTH = 128
DEFAULT_WINDOW_SIZE = 10000
#: Discovery time of `topic list` / `node list`. Measured with the Fast DDS wheels and
#: localhost discovery on the project machines (90 fresh probes against a running graph): a
#: new participant finds most others within 0.5 s, but about one time in three it finds one of
#: them only 2-3.1 s later (a lost first exchange is repaired at the next 3 s period).
DEFAULT_SPIN_TIME = 3.5
#: How long `topic echo/hz` wait for a publisher of the topic before giving up.
DEFAULT_TOPIC_TIMEOUT = 10.0


# --------------------------------------------------------------------------------------------
# Message formatting (as rosidl_runtime_py.convert does it)


class _EchoDumper(yaml.Dumper):
    """yaml.Dumper that writes OrderedDicts as plain mappings in insertion order."""


def _represent_ordereddict(dumper, data):
    items = [(dumper.represent_data(k), dumper.represent_data(v)) for k, v in data.items()]
    return yaml.nodes.MappingNode("tag:yaml.org,2002:map", items)


_EchoDumper.add_representer(OrderedDict, _represent_ordereddict)


def _is_message(value: Any) -> bool:
    return hasattr(value, "__slots__") and hasattr(value, "get_fields_and_field_types")


def message_to_ordereddict(msg: Any, *, truncate_length: int | None = None,
                           no_arr: bool = False, no_str: bool = False) -> OrderedDict:
    """The message's fields in .msg order, sequences as lists (truncated as ros2 does)."""
    d = OrderedDict()
    for slot, field_type in zip(msg.__slots__, msg.SLOT_TYPES):
        d[slot[1:]] = _convert_value(getattr(msg, slot, None), field_type=field_type,
                                     truncate_length=truncate_length, no_arr=no_arr,
                                     no_str=no_str)
    return d


def _convert_value(value: Any, *, field_type: Any = None, truncate_length: int | None = None,
                   no_arr: bool = False, no_str: bool = False) -> Any:
    import numpy

    kw = dict(truncate_length=truncate_length, no_arr=no_arr, no_str=no_str)
    if isinstance(value, bytes):
        if truncate_length is not None and len(value) > truncate_length:
            return "".join(chr(c) for c in value[:truncate_length]) + "..."
        return "".join(chr(c) for c in value)
    if isinstance(value, str):
        if no_str:
            return f"<string length: <{len(value)}>>"
        if truncate_length is not None and len(value) > truncate_length:
            return value[:truncate_length] + "..."
        return value
    if isinstance(value, (list, tuple, array.array, numpy.ndarray)):
        typename = tuple if isinstance(value, tuple) else list
        if no_arr and field_type is not None:
            return f"<sequence type: {_type_name(field_type)}, length: {len(value)}>"
        if truncate_length is not None and len(value) > truncate_length:
            return typename([_convert_value(v, **kw) for v in value[:truncate_length]]
                            + ["..."])
        return typename([_convert_value(v, **kw) for v in value])
    if isinstance(value, dict):
        return {_convert_value(k): _convert_value(v, **kw) for k, v in value.items()}
    if isinstance(value, numpy.number):
        return value.item()
    if isinstance(value, numpy.bool_):
        return bool(value)
    if isinstance(value, (bool, int, float)) or value is None:
        return value
    return message_to_ordereddict(value, **kw)


def _type_name(field_type: Any) -> str:
    inner = getattr(field_type, "value_type", field_type)
    return getattr(inner, "typename", None) or "/".join(getattr(inner, "namespaced_name",
                                                                lambda: [str(inner)])())


def message_to_yaml(msg: Any, *, truncate_length: int | None = None, no_arr: bool = False,
                    no_str: bool = False) -> str:
    """YAML of a message, as ``rosidl_runtime_py.message_to_yaml`` (block style)."""
    return yaml.dump(message_to_ordereddict(msg, truncate_length=truncate_length,
                                            no_arr=no_arr, no_str=no_str),
                     Dumper=_EchoDumper, allow_unicode=True, width=sys.maxsize,
                     default_flow_style=False)


def format_echo(value: Any, *, truncate_length: int | None = DEFAULT_TRUNCATE_LENGTH,
                no_arr: bool = False, no_str: bool = False) -> str:
    """What ``topic echo`` prints for one message (or selected field), ending with
    ``---\\n``."""
    if _is_message(value):
        return message_to_yaml(value, truncate_length=truncate_length, no_arr=no_arr,
                               no_str=no_str) + "---\n"
    converted = _convert_value(value, truncate_length=truncate_length)
    if isinstance(converted, (list, tuple)):
        return yaml.dump(list(converted), Dumper=_EchoDumper, allow_unicode=True,
                         width=sys.maxsize, default_flow_style=False) + "---\n"
    if isinstance(value, (bytes, array.array)) or type(value).__module__ == "numpy":
        value = converted
    return f"{value}\n---\n"


def parse_field(field: str | None) -> list[str] | None:
    """``"a.b.0"`` -> ``["a", "b", "0"]``; None stays None."""
    if field is None:
        return None
    parts = field.strip().split(".")
    if not field.strip() or not all(parts):
        raise InspectError(f"invalid field '{field}' (expected names separated by dots, e.g. "
                           "header.stamp.sec)")
    return parts


def select_field(msg: Any, path: list[str] | None, *, field: str | None = None) -> Any:
    """Follow ``path`` (attribute names; numeric parts index sequences) into ``msg``."""
    if not path:
        return msg
    value = msg
    for i, part in enumerate(path):
        try:
            if part.lstrip("-").isdigit() and not _is_message(value):
                value = value[int(part)]
            else:
                if not _is_message(value) or f"_{part}" not in value.__slots__:
                    raise AttributeError(part)
                value = getattr(value, part)
        except (AttributeError, IndexError, TypeError):
            where = ".".join(path[:i]) or "the message"
            what = type(value).__name__ if not _is_message(value) else \
                _msg_type_name(type(value))
            raise InspectError(f"invalid field '{field or '.'.join(path)}': {where} "
                               f"({what}) has no field or element '{part}'") from None
    return value


def _msg_type_name(cls: type) -> str:
    module = cls.__module__.split(".")
    return f"{module[0]}/msg/{cls.__name__}" if module else cls.__name__


def check_field(cls: type, path: list[str] | None, field: str) -> None:
    """Validate the attribute names of ``path`` against a default instance of ``cls``."""
    if not path:
        return
    value = cls()
    for i, part in enumerate(path):
        if part.lstrip("-").isdigit():
            return  # an index: checked on each message (sequences are empty by default)
        select_field(value, [part], field=field)
        value = getattr(value, part)


# --------------------------------------------------------------------------------------------
# Rate statistics (as ros2 topic hz)


@dataclasses.dataclass
class HzReport:
    """One ``topic hz`` report: rate (Hz), min/max/std dev of the intervals (s), window."""

    rate: float
    min_delta: float
    max_delta: float
    std_dev: float
    window: int

    def format(self) -> str:
        return (f"average rate: {self.rate:.3f}\n\tmin: {self.min_delta:.3f}s max: "
                f"{self.max_delta:.3f}s std dev: {self.std_dev:.5f}s window: {self.window}")


class HzStats:
    """Receive-time statistics of one topic, with ros2's windowing and report pacing: a report
    at most once per second of message time, the first one second after the first interval."""

    def __init__(self, window: int = DEFAULT_WINDOW_SIZE) -> None:
        if window <= 0:
            raise InspectError(f"window must be a positive number of messages, got {window}")
        self.window = int(window)
        self.times: list[int] = []
        self._t0 = -1
        self._tn = 0
        self._last_printed = 0

    def add(self, t_ns: int) -> None:
        """A message received at ``t_ns`` (nanoseconds, monotonic)."""
        if self._t0 < 0 or self._t0 > t_ns:
            self._t0 = t_ns
            self._tn = t_ns
            self.times = []
            return
        self.times.append(t_ns - self._tn)
        self._tn = t_ns
        if len(self.times) > self.window:
            self.times.pop(0)

    def stats(self) -> HzReport | None:
        """Statistics of the current window (None before the second message)."""
        n = len(self.times)
        if not n:
            return None
        mean = sum(self.times) / n
        rate = 1.0 / mean if mean > 0 else 0.0
        std = math.sqrt(sum((x - mean) ** 2 for x in self.times) / n)
        return HzReport(rate * 1e9, min(self.times) * 1e-9, max(self.times) * 1e-9,
                        std * 1e-9, n)

    def report(self) -> HzReport | None:
        """A report when one is due (ros2's pacing), else None."""
        if not self.times:
            return None
        if self._last_printed == 0:
            self._last_printed = self._tn
            return None
        if self._tn < self._last_printed + 1_000_000_000:
            return None
        self._last_printed = self._tn
        return self.stats()


# --------------------------------------------------------------------------------------------
# Joining the graph


def domain_from_env() -> int:
    """``ROS_DOMAIN_ID`` from the environment (0 if unset), validated."""
    text = os.environ.get("ROS_DOMAIN_ID", "").strip()
    if not text:
        return 0
    try:
        value = int(text)
    except ValueError:
        raise InspectError(f"ROS_DOMAIN_ID={text!r} is not an integer") from None
    if not 0 <= value <= 232:
        raise InspectError(f"ROS_DOMAIN_ID={value} is out of the valid range 0..232")
    return value


def is_hidden_name(name: str) -> bool:
    """A topic/node name is hidden if any of its components starts with ``_``."""
    return any(part.startswith("_") for part in name.split("/") if part)


class GraphProbe:
    """A hidden node in its own context, joined to ``domain_id`` (default: from the env)."""

    def __init__(self, domain_id: int | None = None) -> None:
        import rclpy
        from rclpy.context import Context
        from rclpy.executors import SingleThreadedExecutor
        from rclpy.signals import SignalHandlerOptions

        self.domain_id = domain_from_env() if domain_id is None else int(domain_id)
        os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
        os.environ.pop("ROS_STATIC_PEERS", None)
        self.context = Context()
        rclpy.init(context=self.context, domain_id=self.domain_id,
                   signal_handler_options=SignalHandlerOptions.NO)
        try:
            self.node = rclpy.create_node(f"_arm_cli_{os.getpid()}", context=self.context,
                                          start_parameter_services=False, enable_rosout=False)
            self.executor = SingleThreadedExecutor(context=self.context)
            self.executor.add_node(self.node)
        except BaseException:
            self.context.try_shutdown()
            raise

    # graph queries
    def topics(self, include_hidden: bool = False) -> list[tuple[str, list[str]]]:
        return sorted((n, sorted(t)) for n, t in self.node.get_topic_names_and_types()
                      if include_hidden or not is_hidden_name(n))

    def nodes(self, include_hidden: bool = False) -> list[str]:
        own = (self.node.get_name(), self.node.get_namespace())
        names = []
        for name, ns in self.node.get_node_names_and_namespaces():
            if (name, ns) == own or (not include_hidden and name.startswith("_")):
                continue
            names.append(ns + ("" if ns.endswith("/") else "/") + name)
        return sorted(names)

    def settle(self, spin_time: float, snapshot) -> Any:
        """Let discovery run for at least ``spin_time`` s and until ``snapshot()`` has not
        changed for 0.3 s (at most ``spin_time`` + 2 s); return the last snapshot."""
        start = time.monotonic()
        last = snapshot()
        changed = start
        while True:
            self.executor.spin_once(timeout_sec=0.05)
            now = time.monotonic()
            current = snapshot()
            if current != last:
                last, changed = current, now
            if now - start >= spin_time and (now - changed >= 0.3
                                             or now - start >= spin_time + 2.0):
                return last

    def full_topic_name(self, topic: str) -> str:
        from rclpy.exceptions import InvalidTopicNameException
        from rclpy.expand_topic_name import expand_topic_name
        from rclpy.validate_full_topic_name import validate_full_topic_name

        try:
            name = expand_topic_name(topic, self.node.get_name(), self.node.get_namespace())
            validate_full_topic_name(name)
        except (InvalidTopicNameException, ValueError, Exception) as exc:
            reason = str(exc).splitlines()[0] if str(exc) else "invalid"
            raise InspectError(f"invalid topic name '{topic}': {reason}") from None
        return name

    def wait_for_topic(self, topic: str, timeout: float) -> tuple[str, type, list]:
        """Wait until ``topic`` has a publisher; return (full name, message class,
        publisher infos). :class:`TopicNotFoundError` after ``timeout`` s."""
        name = self.full_topic_name(topic)
        deadline = time.monotonic() + timeout
        while True:
            pubs = self.node.get_publishers_info_by_topic(name)
            if pubs:
                break
            if time.monotonic() >= deadline:
                raise TopicNotFoundError(
                    f"topic '{name}' not found: no publisher seen in ROS domain "
                    f"{self.domain_id} within {timeout:g} s (localhost discovery; is "
                    "ROS_DOMAIN_ID the one the graph printed?)")
            self.executor.spin_once(timeout_sec=0.05)
        types = sorted({p.topic_type for p in pubs})
        if len(types) > 1:
            raise InspectError(f"topic '{name}' has more than one type: {', '.join(types)}")
        return name, _message_class(types[0]), pubs

    def close(self) -> None:
        try:
            self.executor.remove_node(self.node)
            self.executor.shutdown(timeout_sec=1.0)
            self.node.destroy_node()
        finally:
            self.context.try_shutdown()

    def __enter__(self) -> "GraphProbe":
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def _message_class(type_name: str) -> type:
    parts = type_name.split("/")
    if len(parts) != 3:
        raise InspectError(f"cannot handle topic type '{type_name}'")
    try:
        return getattr(importlib.import_module(f"{parts[0]}.{parts[1]}"), parts[2])
    except (ImportError, AttributeError):
        raise InspectError(f"message type '{type_name}' is not available in this Python "
                           f"environment ({sys.prefix})") from None


def _echo_qos(pubs: Iterable, depth: int = 100):
    from rclpy.qos import (DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy)

    pubs = list(pubs)
    reliable = bool(pubs) and all(p.qos_profile.reliability == ReliabilityPolicy.RELIABLE
                                  for p in pubs)
    transient = bool(pubs) and all(p.qos_profile.durability == DurabilityPolicy.TRANSIENT_LOCAL
                                   for p in pubs)
    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=depth,
                      reliability=ReliabilityPolicy.RELIABLE if reliable
                      else ReliabilityPolicy.BEST_EFFORT,
                      durability=DurabilityPolicy.TRANSIENT_LOCAL if transient
                      else DurabilityPolicy.VOLATILE)


def _write(out: TextIO | None, text: str) -> None:
    out = out or sys.stdout
    out.write(text)
    out.flush()


# --------------------------------------------------------------------------------------------
# Commands


def topic_list(*, domain_id: int | None = None, show_types: bool = False, count: bool = False,
               include_hidden: bool = False, spin_time: float = DEFAULT_SPIN_TIME,
               out: TextIO | None = None) -> list[tuple[str, list[str]]]:
    """Print the topics of the domain (``ros2 topic list [-t] [-c]``); return them."""
    with GraphProbe(domain_id) as probe:
        topics = probe.settle(spin_time, lambda: probe.topics(include_hidden))
    if count:
        _write(out, f"{len(topics)}\n")
    else:
        lines = [f"{n} [{', '.join(t)}]" if show_types else n for n, t in topics]
        _write(out, "".join(line + "\n" for line in lines))
    return topics


def node_list(*, domain_id: int | None = None, count: bool = False,
              include_hidden: bool = False, spin_time: float = DEFAULT_SPIN_TIME,
              out: TextIO | None = None, err: TextIO | None = None) -> list[str]:
    """Print the nodes of the domain (``ros2 node list [-a] [-c]``); return them."""
    with GraphProbe(domain_id) as probe:
        nodes = probe.settle(spin_time, lambda: probe.nodes(include_hidden))
    if count:
        _write(out, f"{len(nodes)}\n")
    else:
        _write(out, "".join(n + "\n" for n in nodes))
    if len(set(nodes)) != len(nodes):
        _write(err or sys.stderr, "WARNING: Be aware that there are nodes in the graph that "
                                  "share an exact name, which can have unintended side "
                                  "effects.\n")
    return nodes


def topic_echo(topic: str, *, domain_id: int | None = None, once: bool = False,
               count: int | None = None, field: str | None = None,
               timeout: float = DEFAULT_TOPIC_TIMEOUT,
               duration: float | None = None,
               truncate_length: int | None = DEFAULT_TRUNCATE_LENGTH, no_arr: bool = False,
               no_str: bool = False, out: TextIO | None = None) -> int:
    """Print messages of ``topic`` (``ros2 topic echo``) until Ctrl-C, ``once``, ``count``
    messages or ``duration`` seconds; return how many were printed."""
    path = parse_field(field)
    if count is not None and count <= 0:
        raise InspectError(f"--count must be a positive number of messages, got {count}")
    limit = 1 if once else count
    printed = 0
    with GraphProbe(domain_id) as probe:
        name, cls, pubs = probe.wait_for_topic(topic, timeout)
        check_field(cls, path, field or "")

        def on_msg(msg) -> None:
            nonlocal printed
            if limit is not None and printed >= limit:
                return
            value = select_field(msg, path, field=field)
            _write(out, format_echo(value, truncate_length=truncate_length, no_arr=no_arr,
                                    no_str=no_str))
            printed += 1

        probe.node.create_subscription(cls, name, on_msg, _echo_qos(pubs))
        start = time.monotonic()
        try:
            while limit is None or printed < limit:
                if duration is not None and time.monotonic() - start >= duration:
                    break
                probe.executor.spin_once(timeout_sec=0.05)
        except KeyboardInterrupt:
            pass
    return printed


def topic_hz(topic: str, *, domain_id: int | None = None, window: int = DEFAULT_WINDOW_SIZE,
             timeout: float = DEFAULT_TOPIC_TIMEOUT, duration: float | None = None,
             out: TextIO | None = None) -> list[HzReport]:
    """Print the receive rate of ``topic`` once per second (``ros2 topic hz``) until Ctrl-C or
    ``duration`` seconds; return the reports printed."""
    stats = HzStats(window)
    reports: list[HzReport] = []
    with GraphProbe(domain_id) as probe:
        name, cls, pubs = probe.wait_for_topic(topic, timeout)
        probe.node.create_subscription(cls, name, lambda _raw: stats.add(time.monotonic_ns()),
                                       _echo_qos(pubs), raw=True)
        start = time.monotonic()
        try:
            while duration is None or time.monotonic() - start < duration:
                probe.executor.spin_once(timeout_sec=0.05)
                rep = stats.report()
                if rep is not None:
                    reports.append(rep)
                    _write(out, rep.format() + "\n")
        except KeyboardInterrupt:
            pass
    return reports
