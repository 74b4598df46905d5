"""The compiled core of the IK (numba, cached; see :mod:`arm_model.kernels.jit`).

- :mod:`.lever`: the imposed grip pose, twist and acceleration of a lever;
- :mod:`.springs`: the ergonomic springs;
- :mod:`.solver`: the three levels (position Newton on the KKT system, velocity, acceleration);
- :mod:`.tracker`: one whole sample (:func:`~.tracker.step`) and many (:func:`~.tracker.track`),
  with failures returned as status codes.

:class:`arm_ik.tracker.LeverIK` is the Python API over these.
"""
