r"""Subject-specific model parameters: a preset's segments plus the scaled thesis geometry.

Scaling rule (thesis 4.3.5: "muscle lengths and peak isometric forces were scaled linearly on
body weight and stature"), made exact here:

* Segment scale factors :math:`s_h = L_{hum}/0.300`, :math:`s_f = L_{forearm}/0.250`,
  :math:`s_{hand} = L_{hand}/0.100` (reference lengths of thesis Table 4).
* Muscle attachment points (thesis Tables 5-6) are measured from each bone's proximal condyle
  (thesis 2.2: "each bone's reference system is situated in the center of its proximal
  condyle"), i.e. from the ulna's (0, +d, 0), the radius' (0, -d, 0) and the hand's (0, -d, 0)
  of the Table 4 frames (d = 16 mm); :func:`build_parameters` adds those offsets before scaling,
  so every point is then in its body's Table 4 frame (``geometry.yaml`` ``muscle_points_from``;
  ``body_frame`` keeps the table coordinates as they are). Humerus and trunk frames sit at their
  proximal condyle either way. The reading and its numbers are in ``docs/decisions.md``.
* Every point given in a body frame (centres of mass, muscle attachments) is scaled by that
  body's factor; trunk points (muscle origins on the fixed shoulder frame) scale with the
  humerus. The hand is the exception across its width: its x coordinates scale with
  :math:`s_{hand}` but its y and z coordinates with the forearm factor :math:`s_f`, like the
  forearm axis offset (16 mm) they are measured against, so that the hand's proximal point stays
  the radius distal end and every hand attachment keeps its side of the wrist centre (isotropic
  hand scaling moved the radial wrist muscles across the wrist centre and flipped their
  deviation moment for the 68 mm hand of Table 14).
* Optimal length: :math:`L_0' = L_0 \, l'_{ref} / l_{ref}`, with :math:`l_{ref}` the muscle
  path length in the reference posture q = 0 before and after scaling. Each muscle thus keeps
  its thesis length ratio :math:`x = l/L_0` in the reference posture, i.e. its operating
  range on the force-length curve (for a uniformly scaled arm this is exactly "L0 linear in
  segment length").
* Peak isometric force: :math:`F_0' = F_0 \, m / 80\,\mathrm{kg}` (thesis Table 3 subject).
* Masses and inertias are the preset's own (thesis Tables 3, 14, 15), not scaled.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .data import BODIES, Geometry, JointData, MuscleData, Preset

#: Body mass of the subject the thesis' muscle data describe (Table 3) [kg].
REFERENCE_BODY_MASS = 80.0

TRUNK, HUMERUS, ULNA, RADIUS, HAND = range(5)
BODY_INDEX = {name: i for i, name in enumerate(BODIES)}


@dataclass(frozen=True)
class ArmParameters:
    """Right-arm model parameters in SI, for one subject.

    Body order everywhere: trunk (fixed shoulder frame), humerus, ulna, radius, hand.

    Attributes:
        preset: The subject the parameters were built from.
        humerus_length, forearm_length, hand_length: Segment lengths [m].
        axis_offset: Forearm axis offset d [m]: radius axis at y = -d, ulna axis at y = +d.
        mass: Masses of the 4 moving bodies [kg], shape (4,) (humerus, ulna, radius, hand).
        inertia: Principal inertias about the CoM [kg m^2], shape (4, 3).
        com: Centres of mass in body frames [m], shape (4, 3).
        grip: Grip point in the hand frame [m], shape (3,).
        joints: Joint names and ranges.
        muscle_*: Muscle table scaled to the subject (see module docstring).
    """

    preset: Preset
    humerus_length: float
    forearm_length: float
    hand_length: float
    axis_offset: float
    mass: np.ndarray
    inertia: np.ndarray
    com: np.ndarray
    grip: np.ndarray
    joints: JointData
    muscles: MuscleData
    muscle_origin: np.ndarray  # (25,) body index
    muscle_insertion: np.ndarray  # (25,) body index
    optimal_length: np.ndarray  # (25,)
    peak_force: np.ndarray  # (25,)
    p1: np.ndarray  # (25, 3)
    p2: np.ndarray  # (25, 3)


def reference_posture_points(body: np.ndarray, points: np.ndarray, humerus_length: float,
                             forearm_length: float) -> np.ndarray:
    """World positions at q = 0 (all frames aligned, shoulder at the origin) [m], shape (n, 3).

    At q = 0 the humerus frame sits at the shoulder, ulna and radius frames at the elbow centre
    (L_h, 0, 0) and the hand frame at (L_h + L_f, 0, 0).
    """
    origin_x = np.array([0.0, 0.0, humerus_length, humerus_length, humerus_length + forearm_length])
    out = np.array(points, dtype=float)
    out[:, 0] += origin_x[body]
    return out


def condyle_offsets(geometry: Geometry) -> np.ndarray:
    """Position of each body's proximal condyle in its Table 4 frame [m], shape (5, 3), body
    order trunk, humerus, ulna, radius, hand: where Tables 5-6 measure attachments from
    (all zero for ``muscle_points_from: body_frame``)."""
    out = np.zeros((len(BODY_INDEX), 3))
    if geometry.muscle_points_from == "proximal_condyle":
        d = geometry.forearm_axis_offset
        out[ULNA, 1], out[RADIUS, 1], out[HAND, 1] = d, -d, -d
    return out


def build_parameters(preset: Preset, geometry: Geometry, muscles: MuscleData,
                     joints: JointData) -> ArmParameters:
    """Scale the thesis geometry and muscle table to ``preset`` (rule in the module docstring)."""
    seg = preset.segments
    ref = geometry.reference_lengths
    s_h = seg["humerus"].length / ref["humerus"]
    s_f = seg["radius"].length / ref["forearm"]
    s_hand = seg["hand"].length / ref["hand"]
    # Per body and axis: trunk follows the humerus; the hand's width follows the forearm.
    body_scale = np.array([[s_h] * 3, [s_h] * 3, [s_f] * 3, [s_f] * 3, [s_hand, s_f, s_f]])

    origin = np.array([BODY_INDEX[b] for b in muscles.origin])
    insertion = np.array([BODY_INDEX[b] for b in muscles.insertion])
    # Tables 5-6 -> Table 4 body frames (reference lengths), then scaled with the body.
    condyle = condyle_offsets(geometry)
    ref_p1 = muscles.p1 + condyle[origin]
    ref_p2 = muscles.p2 + condyle[insertion]
    p1 = ref_p1 * body_scale[origin]
    p2 = ref_p2 * body_scale[insertion]

    ref_l = np.linalg.norm(
        reference_posture_points(insertion, ref_p2, ref["humerus"], ref["forearm"])
        - reference_posture_points(origin, ref_p1, ref["humerus"], ref["forearm"]), axis=1)
    new_l = np.linalg.norm(
        reference_posture_points(insertion, p2, seg["humerus"].length, seg["radius"].length)
        - reference_posture_points(origin, p1, seg["humerus"].length, seg["radius"].length), axis=1)

    moving = ("humerus", "ulna", "radius", "hand")
    return ArmParameters(
        preset=preset,
        humerus_length=seg["humerus"].length,
        forearm_length=seg["radius"].length,
        hand_length=seg["hand"].length,
        axis_offset=geometry.forearm_axis_offset * s_f,
        mass=np.array([seg[b].mass for b in moving]),
        inertia=np.array([seg[b].inertia for b in moving]),
        com=np.array([geometry.centre_of_mass[b] * body_scale[BODY_INDEX[b]] for b in moving]),
        grip=geometry.grip_point * body_scale[HAND],
        joints=joints,
        muscles=muscles,
        muscle_origin=origin,
        muscle_insertion=insertion,
        optimal_length=muscles.optimal_length * new_l / ref_l,
        peak_force=muscles.peak_force * preset.body_mass / REFERENCE_BODY_MASS,
        p1=p1,
        p2=p2,
    )
