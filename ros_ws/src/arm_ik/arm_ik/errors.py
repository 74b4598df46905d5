"""Exception types of the inverse kinematics."""

from __future__ import annotations


class IKError(Exception):
    """Base class of inverse-kinematics failures (the caller reports them, never publishes NaN)."""


class IKConvergenceError(IKError):
    """Newton's method on the position-level KKT system did not converge."""


class UnreachableTargetError(IKError):
    """The imposed hand pose cannot be reached by the arm (outside its workspace)."""


class TrajectoryJumpError(IKError):
    """The imposed motion jumps between consecutive samples farther than the arm can follow."""
