"""The arm as the kernels see it: one immutable bundle of arrays (:class:`ArmData`).

Everything is in the *internal right-arm* world (the left arm lives in the mirrored cockpit,
see :mod:`arm_model.model`), SI units. :func:`pack` builds it from
:class:`~arm_model.anthropometry.ArmParameters` and a placement.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

#: Body indices, in every (5, ...) array: trunk, humerus, ulna, radius, hand.
TRUNK, HUMERUS, ULNA, RADIUS, HAND = 0, 1, 2, 3, 4


class ArmData(NamedTuple):
    """Constant data of one placed arm (internal right-arm world, SI).

    Attributes:
        humerus_length, forearm_length: L_h, L_f [m].
        pronation_axis: Unit axis of q5 in the ulna frame (positive = pronation), (3,).
        pronation_point: A point of that axis in the ulna frame [m], (3,).
        wrist_in_radius: Wrist centre in the radius frame [m], (3,).
        wrist_in_hand: Wrist centre in the hand frame [m], (3,).
        shoulder: Shoulder centre [m], (3,).
        trunk_rotation: Trunk (shoulder frame) orientation, (3, 3).
        grip: Grip point in the hand frame [m], (3,).
        mass: Masses of humerus, ulna, radius, hand [kg], (4,).
        inertia: Their principal inertias about the CoM [kg m^2], (4, 3).
        com: Their centres of mass in the body frames [m], (4, 3).
        origin_body, insertion_body: Body index of each muscle's origin / insertion, (25,) int.
        origin_point, insertion_point: Those points in their body frames [m], (25, 3).
        optimal_length: L0 [m], (25,).
        peak_force: F0 [N], (25,).
        gravity: Gravity vector [m/s^2], (3,).
    """

    humerus_length: float
    forearm_length: float
    pronation_axis: np.ndarray
    pronation_point: np.ndarray
    wrist_in_radius: np.ndarray
    wrist_in_hand: np.ndarray
    shoulder: np.ndarray
    trunk_rotation: np.ndarray
    grip: np.ndarray
    mass: np.ndarray
    inertia: np.ndarray
    com: np.ndarray
    origin_body: np.ndarray
    insertion_body: np.ndarray
    origin_point: np.ndarray
    insertion_point: np.ndarray
    optimal_length: np.ndarray
    peak_force: np.ndarray
    gravity: np.ndarray


def _array(value, dtype=np.float64) -> np.ndarray:
    # writable (numba would compile a second variant of every callee for read-only arrays)
    return np.ascontiguousarray(value, dtype=dtype).copy()


def pack(params, shoulder: np.ndarray, trunk_rotation: np.ndarray,
         gravity: np.ndarray) -> ArmData:
    """ArmData of ``params`` (:class:`~arm_model.anthropometry.ArmParameters`) with the shoulder
    [m] (3,), trunk orientation (3, 3) and gravity [m/s^2] (3,) already in the internal frame.

    The forearm: radius axis at y = -d, ulna axis at y = +d (d the axis offset); pronation turns
    the radius about the radial-head -> distal-ulna line in the negative sense (for the right
    arm the radius' distal end moves up and medially from palm-up).
    """
    d, lf = params.axis_offset, params.forearm_length
    radial_head = np.array([0.0, -d, 0.0])
    distal_ulna = np.array([lf, d, 0.0])
    u = distal_ulna - radial_head
    return ArmData(
        humerus_length=float(params.humerus_length),
        forearm_length=float(lf),
        pronation_axis=_array(-u / np.linalg.norm(u)),
        pronation_point=_array(radial_head),
        wrist_in_radius=_array([lf, -d, 0.0]),
        wrist_in_hand=_array([0.0, -d, 0.0]),
        shoulder=_array(shoulder),
        trunk_rotation=_array(trunk_rotation),
        grip=_array(params.grip),
        mass=_array(params.mass),
        inertia=_array(params.inertia),
        com=_array(params.com),
        origin_body=_array(params.muscle_origin, np.int64),
        insertion_body=_array(params.muscle_insertion, np.int64),
        origin_point=_array(params.p1),
        insertion_point=_array(params.p2),
        optimal_length=_array(params.optimal_length),
        peak_force=_array(params.peak_force),
        gravity=_array(gravity),
    )
