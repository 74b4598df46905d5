# Collective lever of the Liverpool (HELIFLIGHT-R) simulator as the thesis models it
# (section 4.3.1, Fig. 37) and SPEC section 9. Cockpit frame = world, REP 103 (x forward,
# y left, z up), origin at the pilot's left shoulder centre.
name: collective
description: >-
  Collective lever beside the seat, held with the left hand: 35 deg travel, 50 % at 17.5 deg
  above the horizontal, grip 275 mm from the pivot, rotation about the cockpit y axis; trunk
  reclined 10 deg against the seat back; hand rigidly fixed to the grip, hand y along the
  handle, hand z toward the medial plane.
side: left
shoulder_m: [0.0, 0.0, 0.0]
# Seat-back recline: the trunk frame is pitched back by this angle (R_trunk = Ry(-10 deg)).
trunk_pitch_deg: 10.0
# Pivot position relative to the shoulder. Not in the thesis: chosen (SPEC 9) so that the
# collective_pilot preset at 50 % holds the grip with the upper arm nearly alongside the
# reclined trunk (shoulder_extension 88 deg) and the elbow slightly flexed (elbow_extension
# -30 deg); the other joints of that design posture follow from the grip orientation (solved
# with the ergonomic springs: external rotation -34.5, adduction -21.3, pronation 49.6, ulnar
# deviation 21.5, extension 2.8 deg). Pivot = design grip point - lever, rounded to the mm.
# Less elbow flexion puts the grip near full reach, where the lever's downward motion
# straightens the elbow (a kinematic singularity). The lever is reachable by this pilot from
# about 11 deg (-19 % of travel) upward; lower settings need trunk motion, not modelled.
# `arm model posture --cockpit collective` prints the posture the IK settles in.
pivot_m: [-0.038, 0.109, -0.587]
radius_m: 0.275
# Lever direction at angle 0 (horizontal, pointing forward); the angle is positive upward.
lever_direction: [1.0, 0.0, 0.0]
reference_angle_deg: 17.5
travel_deg: 35.0
# Hand axes at lever angle 0: y along the handle (pivot -> grip), z medial (-y for the left arm).
hand_y_at_zero: [1.0, 0.0, 0.0]
hand_z_at_zero: [0.0, -1.0, 0.0]
