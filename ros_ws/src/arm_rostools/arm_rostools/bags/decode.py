"""Decode a bag's CDR messages without the message classes: from the definition the bag
carries, or, where the bag carries none, from the interface files installed here.

Why: users replay and inspect recordings of other machines and older distributions, whose
types are often not installed in this environment (``msgtypes.is_installed`` is False), and
rosbag2 did not always store a usable definition. What each rosbag2 wrote as the MCAP schema
(``rosbag2_storage_mcap/src/mcap_storage.cpp`` ``create_topic`` and the message definition
source, Humble ``rosbag2_storage_mcap/src/message_definition_cache.cpp``, Iron/Jazzy
``rosbag2_cpp/src/rosbag2_cpp/message_definitions/local_message_definition_source.cpp``):

* a found ``.msg``: encoding ``ros2msg``, the concatenated text; an empty ``.msg`` (e.g.
  ``std_msgs/msg/Empty``) gives 0 bytes of ``ros2msg``, a valid definition of no fields;
* no ``.msg`` but ``.idl``: ``ros2idl`` (mcap_ros2 cannot decode IDL; we fall back to the
  installed ``.msg``);
* no definition at all: encoding ``""`` (Humble: ``""`` or ``"unknown"``) and no data. Iron
  writes this for every service-event topic (``pkg/srv/Name_Event`` has no ``.msg``);
* service events, Jazzy: the ``.srv`` text (``request --- response``), since rosbag2 0.26 after
  a line of 80 ``=`` and ``SRV: pkg/srv/Name``, then the dependencies as ``MSG:`` sections.
  That is not the ``_Event`` message itself, so we build the event's definition as rosidl
  generates it: ``service_msgs/ServiceEventInfo info``, ``Name_Request[<=1] request``,
  ``Name_Response[<=1] response``.

The decoded objects are mcap_ros2's: attribute access by field name, as on ROS messages.
"""

from __future__ import annotations

import re
from collections.abc import Callable
from typing import Any

from . import schema as schema_mod

SERVICE_EVENT_TOPIC_SUFFIX = "/_service_event"   # RCL_SERVICE_INTROSPECTION_TOPIC_POSTFIX
SERVICE_EVENT_TYPE_SUFFIX = "_Event"

#: service_msgs/msg/ServiceEventInfo.msg (ros2/rcl_interfaces, Iron and Jazzy), fields only;
#: used when service_msgs is not installed here (the bag never carries it).
SERVICE_EVENT_INFO = ("uint8 event_type\nbuiltin_interfaces/Time stamp\nchar[16] client_gid\n"
                      "int64 sequence_number\n")
_SECTION = re.compile(r"^={3,}$", re.MULTILINE)
_HEADER = re.compile(r"^(MSG|SRV|IDL):\s+(\S+)\s*$", re.MULTILINE)
_SPLIT = re.compile(r"^---\s*$", re.MULTILINE)


class DefinitionUnavailable(LookupError):
    """Neither the bag nor this environment has a definition mcap_ros2 can decode with."""


def is_service_event(topic: str, type_name: str) -> bool:
    """rosbag2_cpp ``is_service_event_topic``: name ends in ``/_service_event`` and the type
    is ``pkg/srv/Name_Event``."""
    return (len(topic) > len(SERVICE_EVENT_TOPIC_SUFFIX)
            and topic.endswith(SERVICE_EVENT_TOPIC_SUFFIX) and is_service_event_type(type_name))


def is_service_event_type(type_name: str) -> bool:
    return "/srv/" in type_name and type_name.endswith(SERVICE_EVENT_TYPE_SUFFIX) and len(
        type_name) > len(SERVICE_EVENT_TYPE_SUFFIX)


def service_type(type_name: str) -> str:
    """``pkg/srv/Name_Event`` -> ``pkg/srv/Name``."""
    return type_name[:-len(SERVICE_EVENT_TYPE_SUFFIX)]


def _sections(text: str) -> list[str]:
    return [s.strip("\n") for s in _SECTION.split(text)]


def _event_definition(type_name: str, srv_text: str, deps: list[str]) -> str:
    """The ros2msg text of ``pkg/srv/Name_Event`` from the .srv text and its dependency
    sections (each ``MSG: pkg/Type`` + text)."""
    package, _, name = schema_mod.split_type_name(service_type(type_name))
    parts = _SPLIT.split(srv_text, maxsplit=1)
    request, response = (parts + [""])[:2]
    try:
        info = schema_mod.message_definition("service_msgs/msg/ServiceEventInfo")[1]
    except (schema_mod.DefinitionNotFound, RecursionError):
        info = SERVICE_EVENT_INFO
    sep = schema_mod.SEPARATOR
    # rosidl names them Name_Request/_Response; mcap_ros2's vendored rosidl parser rejects
    # "_" in a message name, so the sections are named NameRequest/NameResponse.
    main = (f"service_msgs/ServiceEventInfo info\n{package}/{name}Request[<=1] request\n"
            f"{package}/{name}Response[<=1] response\n")
    out = [main, f"MSG: service_msgs/ServiceEventInfo\n{info}",
           f"MSG: {package}/{name}Request\n{request.strip()}\n",
           f"MSG: {package}/{name}Response\n{response.strip()}\n"]
    out += deps
    return f"\n{sep}\n".join(s.rstrip("\n") for s in out) + "\n"


def _split_srv_schema(text: str) -> tuple[str, list[str]] | None:
    """(.srv text, dependency sections) of a service schema rosbag2 wrote, or None if the text
    is already a message definition (e.g. written by a tool that expanded the event)."""
    sections = _sections(text)
    if sections and sections[0] == "" and len(sections) > 1:
        sections = sections[1:]          # starts with the separator (rosbag2 0.26 SRV form)
    if not sections:
        return None
    first = sections[0]
    header = _HEADER.match(first)
    if header and header[1] == "SRV":
        first = first[header.end():].lstrip("\n")
    elif header:
        return None
    if not _SPLIT.search(first):
        return None
    return first, [s for s in sections[1:] if s]


def _installed_service(type_name: str) -> str:
    """The event definition from the installed .srv file and its dependencies."""
    srv = service_type(type_name)
    package, _, name = schema_mod.split_type_name(srv)
    for share in schema_mod.share_dirs():
        path = share / package / "srv" / f"{name}.srv"
        if path.is_file():
            text = path.read_text("utf-8")
            deps = []
            for dep in schema_mod.msg_dependencies(text, package):
                encoding, dep_text = schema_mod.message_definition(dep)
                if encoding != "ros2msg":
                    raise DefinitionUnavailable(f"{dep} has no .msg definition here")
                deps.append(f"MSG: {dep}\n{dep_text}")
            return _event_definition(type_name, text, deps)
    raise DefinitionUnavailable(f"{srv} is not installed here")


def definition(type_name: str, encoding: str, data: bytes) -> tuple[str, str]:
    """(ros2msg text, source) to decode ``type_name`` with; source is "bag" or "installed".
    Raises :class:`DefinitionUnavailable`."""
    text = bytes(data).decode("utf-8", errors="replace") if data else ""
    if is_service_event_type(type_name):
        if encoding == "ros2msg" and text.strip():
            split = _split_srv_schema(text)
            if split is None:
                return text, "bag"
            return _event_definition(type_name, *split), "bag"
        try:
            return _installed_service(type_name), "installed"
        except (schema_mod.DefinitionNotFound, RecursionError, ValueError) as exc:
            raise DefinitionUnavailable(f"no definition of {type_name} in the bag and "
                                        f"none installed here ({exc})") from None
    if encoding == "ros2msg":
        return text, "bag"             # 0 bytes: a message without fields (valid)
    try:
        local_encoding, local = schema_mod.message_definition(type_name)
    except (schema_mod.DefinitionNotFound, RecursionError, ValueError):
        local_encoding, local = "", ""
    if local_encoding == "ros2msg":
        return local, "installed"
    what = f"a {encoding} definition" if encoding else "no definition"
    raise DefinitionUnavailable(f"the bag has {what} of {type_name} and no .msg of it is "
                                f"installed here")


class Decoders:
    """Decoder functions, built once per distinct (type, schema encoding, schema data)."""

    def __init__(self) -> None:
        from mcap_ros2.decoder import DecoderFactory
        self._factory = DecoderFactory()
        self._cache: dict[tuple[str, str, bytes], tuple[Callable[[bytes], Any], str]] = {}

    def get(self, type_name: str, encoding: str, data: bytes) -> tuple[Callable[[bytes], Any],
                                                                         str]:
        """(decode function, definition source); raises :class:`DefinitionUnavailable` or
        ValueError (a definition mcap_ros2 cannot parse)."""
        key = (type_name, encoding, bytes(data))
        hit = self._cache.get(key)
        if hit is not None:
            return hit
        from mcap.records import Schema
        text, source = definition(type_name, encoding, data)
        name = type_name
        if is_service_event_type(type_name):  # "_" is not valid in mcap_ros2's names
            name = type_name[:-len(SERVICE_EVENT_TYPE_SUFFIX)] + "Event"
        record = Schema(id=len(self._cache) + 1, name=name, encoding="ros2msg",
                        data=text.encode("utf-8"))
        try:
            decoder = self._factory.decoder_for("cdr", record)
        except Exception as exc:  # the vendored rosidl parser raises many kinds
            raise ValueError(f"definition of {type_name} does not parse: {exc}") from None
        if decoder is None:
            raise ValueError(f"no CDR decoder for {type_name}")
        self._cache[key] = (decoder, source)
        return decoder, source
