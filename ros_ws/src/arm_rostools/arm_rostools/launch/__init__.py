"""Graph launcher: start a set of ROS 2 nodes as separate processes, watch them, stop them.

A small, tested stand-in for ``launch``/``launch_ros`` (not available as wheels), split as
they are: :mod:`.graph` (description, YAML), :mod:`.validate` (its rules), :mod:`.command`
(a node's command line), :mod:`.runner` (supervision), :mod:`.output` (node output),
:mod:`.child` (the node-process entry), :mod:`.api` (:func:`launch`, the foreground runner),
:mod:`.description` (Python launch descriptions: ``generate_graph(**arguments)``).
The graph file format, the exit policies and the stop sequence, with examples, are in
``docs/rostools/launch.md``. ``python -m arm_rostools.launch GRAPH.yaml`` is ``arm launch``.
"""

from __future__ import annotations

from .api import launch
from .description import load_description
from .graph import Graph, NodeSpec, load_graph
from .output import OutputSink, default_sink
from .runner import (
                     EXIT_INTERRUPTED,
                     EXIT_NODE_FAILED,
                     EXIT_TERMINATED,
                     GraphResult,
                     GraphRun,
                     describe_exit,
)

__all__ = [
    "NodeSpec", "Graph", "GraphRun", "GraphResult", "OutputSink", "default_sink", "launch",
    "load_description", "load_graph", "describe_exit", "EXIT_NODE_FAILED", "EXIT_INTERRUPTED",
    "EXIT_TERMINATED",
]
