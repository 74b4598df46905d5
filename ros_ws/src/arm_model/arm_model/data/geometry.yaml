# Body-frame geometry of the reference model, thesis Table 4 (mm, right arm: x along the
# bone's mechanical axis, y medial, z superior; every frame at the bone's proximal condyle
# centre). Radius and ulna frames are both at the elbow centre (humerus distal end); the radius
# axis runs at y = -offset, the ulna axis at y = +offset. The hand's proximal point
# (0, -offset, 0) is the wrist centre and coincides with the radius distal end.
# Lengths here are the reference lengths the presets scale from.
source: "Thesis Table 4"
reference_lengths_mm: {humerus: 300, forearm: 250, hand: 100}
forearm_axis_offset_mm: 16
centre_of_mass_mm:
  humerus: [150, 0, 0]
  radius: [159, 0, 0]
  ulna: [78, 0, 0]
  hand: [51, 0, 0]
# The grip point (where the hand holds a control, and where hand pose, Jacobian and impedance
# are taken) is the hand's centre of mass unless a cockpit says otherwise (SPEC section 4).
grip_point_mm: [51, 0, 0]
