"""Exception types of the pipeline contracts.

:class:`PipelineError` is the root of what a stage raises for a sample it cannot process (its
own error types derive from :class:`StageError`) and of contract violations on a topic
(:class:`MessageContractError`). ``str(error)`` is one line.
"""

from __future__ import annotations


class PipelineError(Exception):
    """Base class of pipeline errors (bad input messages, unsolvable samples)."""


class MessageContractError(PipelineError, ValueError):
    """A message on a pipeline topic is not what that topic's contract promises."""


class StageError(PipelineError):
    """A stage cannot process a sample (each stage derives its own error types from it)."""


class SampleTimeError(StageError):
    """Sample stamps on a stage's input are not strictly increasing."""


class StageConfigError(PipelineError, ValueError):
    """A stage parameter is missing, of the wrong type or out of range."""
