"""``ros2 bag info``-style text (rosbag2_py's format_bag_meta_data, Jazzy): service-event
topics (``*/_service_event``, ``pkg/srv/Name_Event``) are listed as services, not topics, and
their events are not counted in ``Messages``."""

from __future__ import annotations

import time
from typing import TYPE_CHECKING

from .decode import SERVICE_EVENT_TOPIC_SUFFIX, is_service_event, service_type

if TYPE_CHECKING:
    from .reader import BagReader

INDENT = " " * 19


def format_file_size(size: int) -> str:
    units = ["B", "KiB", "MiB", "GiB", "TiB"]
    value, index = float(size), 0
    while value >= 1024 and index < 4:
        value /= 1024
        index += 1
    return f"{value:.0f} {units[index]}" if index == 0 else f"{value:.1f} {units[index]}"


def format_seconds(ns: int) -> str:
    return f"{ns // 1_000_000_000}.{ns % 1_000_000_000:09d}"


def format_time_point(ns: int) -> str:
    local = time.localtime(ns // 1_000_000_000)
    date = time.strftime("%b %e %Y", local)
    clock = time.strftime("%H:%M:%S", local)
    return f"{date} {clock}.{ns % 1_000_000_000:09d} ({format_seconds(ns)})"


def format_info(bag: BagReader) -> str:
    start = bag.start_ns if bag.start_ns is not None else 0
    duration = bag.duration_ns
    files = [p.name for p in bag.files]
    lines = ["", "Files:             " + (files[0] if files else "")]
    lines += [INDENT + f for f in files[1:]]
    lines += [
        "Bag size:          " + format_file_size(bag.size_bytes),
        "Storage id:        mcap",
        "ROS Distro:        " + (bag.ros_distro or "unknown"),
        "Duration:          " + format_seconds(duration) + "s",
        "Start:             " + format_time_point(start),
        "End:               " + format_time_point(start + duration),
    ]
    services = [t for t in bag.topics if is_service_event(t.name, t.type)]
    topics = [t for t in bag.topics if not is_service_event(t.name, t.type)]
    lines.append("Messages:          " + str(bag.message_count - sum(t.count for t in services)))
    topic_lines = [f"Topic: {t.name} | Type: {t.type} | Count: {t.count} | "
                   f"Serialization Format: {t.serialization_format}" for t in topics]
    if topic_lines:
        lines.append("Topic information: " + topic_lines[0])
        lines += [INDENT + line for line in topic_lines[1:]]
    else:
        lines.append("Topic information: ")
    service_lines = [f"Service: {t.name[:-len(SERVICE_EVENT_TOPIC_SUFFIX)]} | "
                     f"Type: {service_type(t.type)} | Event Count: {t.count} | "
                     f"Serialization Format: {t.serialization_format}" for t in services]
    lines.append(f"Service:           {len(services)}")
    if service_lines:
        lines.append("Service information: " + service_lines[0])
        lines += [INDENT + "  " + line for line in service_lines[1:]]
    else:
        lines.append("Service information: ")
    return "\n".join(lines) + "\n"


def format_custom_data(custom: dict[str, str]) -> str:
    """The ``Custom data:`` section ``arm bag info`` adds after rosbag2's fields (``ros2 bag
    info`` does not print ``custom_data``): one ``key: value`` per line in the bag's order,
    aligned as the other fields, the further lines of a multi-line value two spaces deeper;
    nothing for a bag without custom data."""
    lines = []
    for key, value in custom.items():
        first, *rest = str(value).splitlines() or [""]
        lines.append(f"{key}: {first}")
        lines += ["  " + line for line in rest]
    if not lines:
        return ""
    return "Custom data:       " + lines[0] + "\n" + "".join(INDENT + line + "\n"
                                                            for line in lines[1:])
