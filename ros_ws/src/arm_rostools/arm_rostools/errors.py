"""Exception types of arm_rostools.

Every error raised for bad user input (a bad parameter, a malformed graph description, an
unknown topic, a corrupt bag) derives from :class:`RosToolsError`, so a command-line front end
can turn it into one line and exit code 2 without catching unrelated bugs. ``str(error)`` is
that line. Bag errors live in :mod:`arm_rostools.bags.errors` and derive from it too.
"""

from __future__ import annotations


class RosToolsError(Exception):
    """Base class of every error raised by arm_rostools for bad input."""


class ParameterError(RosToolsError, ValueError):
    """A node or tool parameter is out of its documented range."""


class InputFormatError(RosToolsError, ValueError):
    """An input file (e.g. a log a player source loader reads) is malformed."""


class GraphError(RosToolsError, ValueError):
    """A graph description (``arm launch GRAPH.yaml`` or :class:`arm_rostools.launch.Graph`)
    is malformed. ``str()`` is one line ``FILE: [node 'NAME': ]PROBLEM``."""


class LaunchError(RosToolsError):
    """A node of a graph could not be started (e.g. its executable cannot be run)."""


class InspectError(RosToolsError, ValueError):
    """`arm topic ...`/`arm node ...` got a bad argument (invalid topic name, unknown field)."""


class TopicNotFoundError(InspectError, LookupError):
    """`arm topic echo/hz`: the topic was not seen in the domain within the timeout."""


class MessageTypeError(RosToolsError, LookupError):
    """A message type name is malformed or its Python class is not installed."""
