"""Test harness: launch a graph, wait for its topics, collect messages, always tear down.

Test-support code (like ``launch_testing``): production code must never import it. Split as
:mod:`.harness` (:func:`launch_graph`, :func:`graph_fixture`, :class:`LaunchedGraph`,
:class:`Topic`), :mod:`.collector` (:class:`Collector`, the in-process subscriber) and
:mod:`.errors`. Usage, guarantees and limits, with examples: ``docs/rostools/testing.md``.
"""

from __future__ import annotations

from .collector import Collector
from .errors import GraphFailed, HarnessError, WaitTimeout
from .harness import LaunchedGraph, Topic, graph_fixture, launch_graph

__all__ = ["Topic", "Collector", "LaunchedGraph", "launch_graph", "graph_fixture",
           "HarnessError", "GraphFailed", "WaitTimeout"]
