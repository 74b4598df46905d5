r"""The arm as the stages after the IK seat it: from the run settings, not from a cockpit.

The IK places the subject in its cockpit (shoulder and trunk from the cockpit's YAML). The
stages after it get the seat as run settings, the arm's side and the seat back's recline
(``side``, ``trunk_pitch_deg``), and place the same subject with :func:`seated_arm`: the
shoulder at the origin of the frame their kinematics is expressed in, the trunk reclined by
:math:`R_{trunk} = R_y(-\text{pitch})` (:func:`~arm_model.rotations.trunk_recline`), which turns
gravity in the shoulder frame as the IK's cockpit does. The posture, the joint torques and the
hand's pose relative to the shoulder are then those of the IK's arm.
"""

from __future__ import annotations

from .model import ArmModel
from .rotations import trunk_recline


def seated_arm(preset: str, side: str, trunk_pitch_deg: float) -> ArmModel:
    """The ``preset`` subject's ``side`` arm, shoulder at the origin, trunk reclined by
    ``trunk_pitch_deg`` [deg] (positive: reclined back).

    Raises:
        UnknownPresetError, UnknownSideError: As :meth:`ArmModel.preset`.
    """
    return ArmModel.preset(preset, side, trunk_rotation=trunk_recline(trunk_pitch_deg))


__all__ = ["seated_arm"]
