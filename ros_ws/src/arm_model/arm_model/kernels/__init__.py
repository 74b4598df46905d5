"""The compiled core of the model (numba): one source of truth per formula.

One concept per module, each a set of ``@kernel`` functions (numba ``njit``, cached; see
:mod:`.jit`) written as readable numpy-style Python that also runs with ``NUMBA_DISABLE_JIT=1``:

- :mod:`.arm`: :class:`ArmData`, the constant arrays of one placed arm;
- :mod:`.so3`: rotations and 3x3 products;
- :mod:`.kinematics`: forward kinematics, point and hand Jacobians, their derivatives;
- :mod:`.muscles`: muscle points, lengths, length Jacobian and Hessians, passive energy terms;
- :mod:`.muscle_law`: the force-length-velocity law and its derivatives;
- :mod:`.dynamics`: M, h, g, inverse dynamics, energies;
- :mod:`.linalg`: small LU and the KKT solve;
- :mod:`.batch`: loops over (N, 7) postures.

:class:`arm_model.ArmModel` is the Python API over these; the stages' own kernels (e.g.
``arm_ik.kernels``) call them directly inside their compiled per-sample iterations.
"""

from .arm import ArmData, pack
from .jit import kernel

__all__ = ["ArmData", "kernel", "pack"]
