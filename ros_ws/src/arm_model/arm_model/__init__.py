"""Musculoskeletal model of the pilot's arm (thesis model, minimal coordinates, SI units).

Quick start::

    from arm_model import ArmModel
    arm = ArmModel.preset("collective_pilot", side="left")
    position, rotation = arm.hand_pose(q)
"""

from .errors import ArmModelError, ModelDataError, UnknownPresetError, UnknownSideError
from .model import GRAVITY, MIRROR, MIRROR6, ArmModel, MuscleGeometry, preset_names

__all__ = [
    "ArmModel", "ArmModelError", "GRAVITY", "MIRROR", "MIRROR6", "ModelDataError",
    "MuscleGeometry", "UnknownPresetError", "UnknownSideError", "preset_names",
]
