"""Exceptions of the test harness.

They derive from ``AssertionError`` on purpose: a graph that does not come up, a node that
dies, messages that do not arrive are test failures (pytest reports them as such), not bad
user input, so they stay out of :class:`arm_rostools.errors.RosToolsError`.
"""

from __future__ import annotations


class HarnessError(AssertionError):
    """A harness expectation failed (a test failure, not bad user input)."""


class GraphFailed(HarnessError):
    """A node of the graph died while the test was waiting or running."""


class WaitTimeout(HarnessError, TimeoutError):
    """Topics did not become ready, or messages did not arrive, within the timeout."""
