"""``interface show``: a message, service or action definition as ``ros2 interface show``
prints it (ros2interface is not in the wheels).

The type's own file verbatim (comments and blank lines kept), each field of a message type
followed by that type's definition one tab deeper, recursively, without its comments and blank
lines (``--all-comments`` keeps them; ``--no-comments`` drops them everywhere, and a field's
trailing comment too). The message texts are the bags' (:func:`arm_rostools.bags.schema.
message_definition`, the .msg files of the interpreter's share directories), so ``arm bag
info`` and ``arm interface show`` can never disagree about a type; a service's or action's own
file is read from the same directories.
"""

from __future__ import annotations

from pathlib import Path

from ..bags.schema import SEPARATOR, DefinitionNotFound, message_definition, share_dirs
from ..errors import InspectError

#: The separators of a service's request and response, an action's goal, result, feedback.
INTERFACE_SEPARATOR = "---"
_KINDS = ("msg", "srv", "action")
#: rosidl_adapter's primitive types (``time`` and ``duration`` for compatibility).
_PRIMITIVES = {"bool", "byte", "char", "float32", "float64", "int8", "uint8", "int16",
               "uint16", "int32", "uint32", "int64", "uint64", "string", "wstring",
               "duration", "time"}


def _split(type_name: str) -> tuple[str, str, str]:
    parts = str(type_name).split("/")
    if len(parts) != 3 or not all(parts):
        raise InspectError(f"invalid interface name '{type_name}': expected three parts "
                           "separated by '/' (e.g. sensor_msgs/msg/JointState)")
    if parts[1] not in _KINDS:
        raise InspectError(f"invalid interface name '{type_name}': the middle part is one of "
                           f"{', '.join(_KINDS)}")
    return parts[0], parts[1], parts[2]


def message_texts(type_name: str) -> dict[str, str]:
    """The .msg text of a message type (``pkg/msg/Name``) and of every type it uses, by
    ``pkg/Name``: the sections of its bag schema (:func:`message_definition`)."""
    package, _, name = _split(type_name)
    try:
        encoding, text = message_definition(f"{package}/msg/{name}")
    except (DefinitionNotFound, ValueError):
        raise _unknown(type_name) from None
    if encoding != "ros2msg":
        raise InspectError(f"'{type_name}' has no .msg definition (only .idl)")
    sections = text.split("\n" + SEPARATOR + "\n")
    texts = {f"{package}/{name}": sections[0]}
    for section in sections[1:]:
        header, _, body = section.partition("\n")
        texts[header.removeprefix("MSG: ")] = body
    return texts


def _unknown(type_name: str) -> InspectError:
    where = ", ".join(str(d) for d in share_dirs())
    return InspectError(f"unknown interface type '{type_name}': no definition under {where}")


def interface_text(type_name: str) -> str:
    """The definition file of ``pkg/(msg|srv|action)/Name`` as installed."""
    package, kind, name = _split(type_name)
    if kind == "msg":
        return message_texts(type_name)[f"{package}/{name}"]
    for share in share_dirs():
        path = Path(share) / package / kind / f"{name}.{kind}"
        if path.is_file():
            return path.read_bytes().decode("utf-8")
    raise _unknown(type_name)


def _is_comment(line: str) -> bool:
    """A comment line as rosidl_adapter reads one: it starts with ``#`` (an indented comment
    belongs to the field above it, so ros2 prints it like a field line)."""
    return line.replace("\t", " ").startswith("#")


def _without_trailing_comment(line: str) -> str:
    """A field or constant line without its comment; any other line as it is."""
    index = line.find("#")
    return line if index < 0 or not line[:index].strip() else line[:index].strip()


def nested_type(line: str, package: str) -> str | None:
    """``pkg/msg/Name`` of the message type a field line declares (``package``: the type the
    line is in, for a type named without package); None for primitives, constants,
    separators, comments and blank lines."""
    text = line.replace("\t", " ")
    index = text.find("#")
    text = (text if index < 0 else text[:index]).strip()
    type_string, _, rest = text.partition(" ")
    rest = rest.strip()
    if not rest or "=" in rest:  # a blank line, a separator or a constant
        return None
    base = type_string.split("[", 1)[0]
    if base in _PRIMITIVES or base.startswith(("string<=", "wstring<=")):
        return None
    parts = base.split("/")
    return f"{parts[0] if len(parts) > 1 else package}/msg/{parts[-1]}"


def show_interface(type_name: str, *, comments: bool = True,
                   nested_comments: bool = False) -> str:
    """The text ``ros2 interface show TYPE`` prints (``comments=False``: ``--no-comments``,
    ``nested_comments``: ``--all-comments``)."""
    package, _, _ = _split(type_name)
    texts: dict[str, str] = {}
    lines: list[str] = []

    def text_of(nested: str) -> str:
        pkg, _, name = nested.split("/")
        if f"{pkg}/{name}" not in texts:
            texts.update(message_texts(nested))
        return texts[f"{pkg}/{name}"]

    def render(text: str, pkg: str, show_comments: bool, level: int) -> None:
        for raw in text.splitlines():
            line = raw.rstrip()
            if not show_comments:
                if not line or _is_comment(line):
                    continue
                if line != INTERFACE_SEPARATOR:
                    line = _without_trailing_comment(line)
            lines.append("\t" * level + line if line else "")
            nested = nested_type(raw, pkg)
            if nested is not None:
                render(text_of(nested), nested.split("/")[0], nested_comments, level + 1)

    render(interface_text(type_name), package, comments, 0)
    return "".join(line + "\n" for line in lines)
