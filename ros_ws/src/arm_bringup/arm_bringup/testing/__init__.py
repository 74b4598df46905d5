"""The pipeline in a test harness (``docs/rostools/testing.md``, "The pipeline in a test"):
:func:`pipeline` and :func:`pipeline_fixture` (:mod:`.pipeline`), on top of
:mod:`arm_rostools.testing`. Test-support code: production code never imports it."""

from .pipeline import DEFAULT_COLLECT, PipelineRun, pipeline, pipeline_fixture

__all__ = ["DEFAULT_COLLECT", "PipelineRun", "pipeline", "pipeline_fixture"]
