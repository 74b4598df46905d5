"""The compiled core of the impedance (numba, cached; see :mod:`arm_model.kernels.jit`).

- :mod:`.linearisation`: the frozen-dynamics linearisation of one instant (joint stiffness and
  damping of the muscles, the geometric and gravity terms reported apart, the mass matrix), the
  bordered systems that carry them to the hand (stiffness, damping, operational-space inertia),
  the transport of a 6x6 matrix to another point, the lever's second-order model, and a loop
  over N instants.

:func:`arm_impedance.linearisation.linearise` is the Python API over these.
"""
