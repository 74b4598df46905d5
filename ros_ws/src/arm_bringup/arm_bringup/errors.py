"""Exception types of arm_bringup (log import, batch and live assembly, the CLI).

Every error raised for bad user input (a malformed log, a bad parameter) is an
:class:`ArmBringupError`, so that the ``arm`` CLI can turn it into a one-line message and exit
code 2 without catching unrelated bugs. ``str(error)`` is that line.
"""

from __future__ import annotations

from arm_rostools import errors as rostools_errors


class ArmBringupError(Exception):
    """Base class of every error raised by arm_bringup for bad input."""


class ParameterError(ArmBringupError, rostools_errors.ParameterError):
    """A parameter value is out of its documented range (e.g. a resampling rate below Nyquist)."""


class LogFormatError(ArmBringupError, rostools_errors.InputFormatError):
    """A collective-lever log (CSV) is malformed or physically implausible.

    ``str()`` is one line naming the file, the physical line (1-based, comment lines counted),
    the column (1-based index and header name) when known, and the problem, e.g.::

        run1.csv: line 12, column 2 (collective_deg): non-numeric value 'abc'

    Attributes:
        path: The file, as the caller named it.
        problem: What is wrong.
        line: 1-based line number in the file, or None (e.g. empty or unreadable file).
        column: 1-based column index, or None.
        column_name: Header name of that column, or None.
    """

    def __init__(self, path, problem: str, line: int | None = None,
                 column: int | None = None, column_name: str | None = None) -> None:
        self.path = str(path)
        self.problem = " ".join(str(problem).split())  # always one line
        self.line = line
        self.column = column
        self.column_name = column_name
        super().__init__(str(self))

    def __str__(self) -> str:
        where = self.path
        if self.line is not None:
            where += f": line {self.line}"
            if self.column is not None:
                where += f", column {self.column}"
                if self.column_name is not None:
                    where += f" ({self.column_name})"
        return f"{where}: {self.problem}"
