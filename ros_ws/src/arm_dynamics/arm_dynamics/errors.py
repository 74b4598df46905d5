"""Exception types of the dynamics stage."""

from __future__ import annotations


class DynamicsError(Exception):
    """Base class of dynamics failures (the caller reports them, never publishes NaN)."""


class DynamicsInputError(DynamicsError):
    """Joint kinematics the dynamics cannot use: not finite, or of the wrong shape."""


class OptimisationSettingsError(DynamicsError):
    """Static-optimisation settings that define no valid QP (weights not positive, ...)."""
