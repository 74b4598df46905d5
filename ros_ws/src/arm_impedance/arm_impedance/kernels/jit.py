"""The ``kernel`` decorator of ``arm_impedance`` (see :mod:`arm_model.kernels.jit`): its cache
digest covers this folder and the model's kernels, which these call into."""

from __future__ import annotations

from pathlib import Path

from arm_model.kernels.jit import KernelSet
from arm_model.kernels.jit import kernel as model_kernels

kernel = KernelSet("arm_impedance", Path(__file__).parent, upstream=(model_kernels,))
