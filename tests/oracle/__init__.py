"""The tests' oracle: the plain-numpy model and IK as they were before the compiled core.

Not a production path. These modules are today's (pre-numba) implementations kept verbatim,
apart from their imports, so that the compiled kernels can be checked against an independent
evaluation of the same formulas at random postures (tests/test_kernels.py, tests/test_ik_core.py)
and so that ``bench/`` can print the compiled rate against this reference in the same run.

- :mod:`oracle.model`: ``ArmModel`` (numpy) with :mod:`oracle.kinematics`,
  :mod:`oracle.dynamics`, :mod:`oracle.muscle_law`, :mod:`oracle.rotations`;
- :mod:`oracle.solver`, :mod:`oracle.chains`, :mod:`oracle.springs`, :mod:`oracle.tracker`: the
  generic three-level redundant IK (also run on the thesis' planar 3-link robot) and the lever
  tracker.

``oracle_model(model)`` gives the numpy twin of a production :class:`arm_model.ArmModel`.
"""

from __future__ import annotations


def oracle_model(model):
    """The oracle ArmModel with the same parameters, side and placement as ``model``."""
    from .model import ArmModel

    return ArmModel(model.params, model.side, model.shoulder, model.trunk_rotation, model.gravity)
