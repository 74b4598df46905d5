"""The compiled core of the dynamics stage (numba, cached; see :mod:`arm_model.kernels.jit`).

- :mod:`.split`: one sample's torque split, c = c0 + B_a a (thesis eqs. 3.54-3.56), written
  straight into the QP's constraint rows, and the solution's forces, torques and residual.

:class:`arm_dynamics.optimisation.StaticOptimisation` is the Python API over these and the QP.
"""
