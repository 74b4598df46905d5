"""Exception types of the arm model.

Every error the model raises on bad input is an :class:`ArmModelError`, so that command-line
tools can turn it into a one-line message and exit code 2 without catching unrelated bugs.
"""

from __future__ import annotations


class ArmModelError(Exception):
    """Base class of every error raised for bad model input."""


class UnknownPresetError(ArmModelError, KeyError):
    """The requested preset name is not defined in the model data."""

    def __init__(self, name: str, known: list[str]) -> None:
        super().__init__(name)
        self.name = name
        self.known = known

    def __str__(self) -> str:
        return f"unknown preset {self.name!r} (known: {', '.join(self.known)})"


class UnknownSideError(ArmModelError, ValueError):
    """The requested side is neither ``"left"`` nor ``"right"``."""

    def __init__(self, side: str) -> None:
        super().__init__(side)
        self.side = side

    def __str__(self) -> str:
        return f"unknown side {self.side!r} (expected 'left' or 'right')"


class ModelDataError(ArmModelError, ValueError):
    """A model data file is missing a field, or a field has the wrong type or value.

    Attributes:
        path: The data file (a path or a package resource name).
        field: Dotted path of the offending field inside the file.
        problem: What is wrong with it.
    """

    def __init__(self, path: str, field: str, problem: str) -> None:
        super().__init__(f"{path}: {field}: {problem}")
        self.path = path
        self.field = field
        self.problem = problem

    def __str__(self) -> str:
        return f"{self.path}: field {self.field!r}: {self.problem}"
