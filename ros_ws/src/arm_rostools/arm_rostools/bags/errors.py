"""Exceptions of the bag library.

Every error names the file (or bag directory) and the problem on one line, so a command-line
front end can print ``arm: error: <str(exc)>`` and exit 2 without a traceback.
"""

from __future__ import annotations

import os

from ..errors import RosToolsError


class BagError(RosToolsError):
    """Base class: a bag cannot be written, read, verified or recovered."""

    def __init__(self, path: str | os.PathLike, problem: str) -> None:
        self.path = str(path)
        self.problem = " ".join(str(problem).split())  # always one line
        super().__init__(f"{self.path}: {self.problem}")


class BagMissingError(BagError):
    """The bag directory, its metadata.yaml or one of its .mcap files does not exist."""


class BagCorruptError(BagError):
    """The file is not a readable MCAP/rosbag2 file (bad magic, bad record, bad metadata)."""


class BagTruncatedError(BagCorruptError):
    """The MCAP file ends early (no footer/summary): its writer did not finish, e.g. killed.
    ``reindex`` recovers every complete chunk."""


class UnknownTopicError(BagError):
    """A topic asked for is not in the bag (or was not declared to the writer)."""

    def __init__(self, path: str | os.PathLike, topic: str, known: list[str] | None = None) -> None:
        self.topic = topic
        hint = f" (topics in the bag: {', '.join(known)})" if known else ""
        super().__init__(path, f"unknown topic '{topic}'{hint}")


class BagExistsError(BagError):
    """The output directory of a new bag already exists and is not empty."""


class BagDecodeError(BagCorruptError):
    """A message cannot be decoded: no usable definition (neither in the bag nor installed
    here), or its bytes do not fit the definition."""
