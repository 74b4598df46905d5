"""``"package.module:attribute"`` references: how graphs, stage descriptions and node runners
name a Python object in a string (the syntax of console-script entry points)."""

from __future__ import annotations

import importlib
from typing import Any


def load_object(reference: str) -> Any:
    """The object ``reference`` names (``attribute`` may be dotted). Raises ImportError,
    AttributeError, or ValueError for a reference without ``:``."""
    module, sep, attr = reference.partition(":")
    if not sep or not module or not attr:
        raise ValueError(f"'{reference}' is not a 'package.module:attribute' reference")
    obj: Any = importlib.import_module(module)
    for part in attr.split("."):
        obj = getattr(obj, part)
    return obj
