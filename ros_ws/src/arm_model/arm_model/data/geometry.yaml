# Body-frame geometry of the reference model, thesis Table 4 (mm, right arm: x along the
# bone's mechanical axis, y medial, z superior). Frames as Table 4 places them: humerus at the
# shoulder centre; radius and ulna frames both at the elbow centre (humerus distal end), the
# radius axis at y = -offset, the ulna axis at y = +offset; the hand frame on the same centre
# line, its proximal point (0, -offset, 0) the wrist centre (the radius distal end).
# Lengths here are the reference lengths the presets scale from.
source: "Thesis Table 4"
reference_lengths_mm: {humerus: 300, forearm: 250, hand: 100}
forearm_axis_offset_mm: 16
# Where the muscle attachment coordinates of Tables 5-6 are measured from. The thesis says it
# twice and differently: its section on the model's bodies (2.2) puts "each bone's reference
# system ... in the center of its proximal condyle", while Table 4 gives the radius' and the
# hand's proximal ends at y = -16 mm and the ulna's at y = +16 mm, i.e. frames on the forearm
# centre line. Table 4's own quantities (ends, centres of mass) are read in Table 4's frames;
# Tables 5-6 are read from the proximal condyles (2.2): ulna points + (0, 16, 0), radius and
# hand points + (0, -16, 0) in those frames. With the centre-line reading ("body_frame") the
# pronator quadratus sits at l/L0 1.45 holding the collective (56 N passive, which then sets
# the posture), anconeus and supinator at 0.34 / 0.37 (no active force) and the peak pronation
# moment is 3.6 N m; with this one 1.06 (1.5 N), 0.57 / 0.69 and 7.3 N m, the shoulder unchanged
# (docs/decisions.md, "Muscle attachments are measured from the proximal condyles").
muscle_points_from: proximal_condyle
centre_of_mass_mm:
  humerus: [150, 0, 0]
  radius: [159, 0, 0]
  ulna: [78, 0, 0]
  hand: [51, 0, 0]
# The grip point (where the hand holds a control, and where hand pose, Jacobian and impedance
# are taken) is the hand's centre of mass unless a cockpit says otherwise (SPEC section 4).
grip_point_mm: [51, 0, 0]
