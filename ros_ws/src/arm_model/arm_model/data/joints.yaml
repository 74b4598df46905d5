# The 7 minimal coordinates, in the thesis order of section 3.1.1, with their physiological
# ranges of motion. Names state the direction of a positive rotation (right arm; the left arm
# is its mirror, so the same name means the same anatomical motion).
#
# Ranges (each joint's range_source names where its numbers come from). The thesis states a
# range for the wrist only, in its upper-limb osteology and arthrology section (2.1.2): the
# wrist joints "allow the flexion and extension of the hand (approximately 85 deg in either
# direction) and its abduction and adduction (approximately 15 deg and 45 deg, respectively)";
# abduction of the hand is radial deviation, adduction ulnar deviation. Those are used. For
# the shoulder, the elbow and the forearm it names the motions but gives no numbers (the only
# other figure there, "up to about 30 deg", is the clavicle's rotation, not a model joint), so
# those keep the active ranges of motion of adult males tabulated by the American Academy of
# Orthopaedic Surgeons (AAOS, "Joint Motion: Method of Measuring and Recording", 1965),
# reproduced in Norkin C.C., White D.J., "Measurement of Joint Motion: A Guide to Goniometry",
# 5th ed., F.A. Davis, 2016, Appendix A: shoulder flexion 180, extension 60, abduction 180,
# internal rotation 70, external rotation 90; elbow flexion 150; forearm pronation 80,
# supination 80 (deg).
# Converted to this model's coordinates (q = 0 is the thesis reference posture: every bone
# anterior, palm up, i.e. the forearm fully supinated). Two model limits are tighter than
# anatomy: glenohumeral abduction is capped at 80 deg, below the coordinate singularity of the
# shoulder Cardan sequence at |q3| = 90 deg (and scapular motion, which supplies the rest of
# anatomical abduction, is not modelled); supination from neutral is capped at 90 deg
# (q5 = 0, the reference posture, palm up).
# The IK's ergonomic springs centre on these ranges (thesis eqs. 3.16-3.19), so the posture
# on a control follows them: the wrist's mid-range is 15 deg ulnar deviation and 0 deg
# flexion with the thesis' ranges (5 deg ulnar and 5 deg flexion with AAOS 30/20 and 80/70).
source: "Thesis 2.1.2 (wrist); AAOS 1965 via Norkin & White 2016, Appendix A (shoulder, elbow, forearm)"
joints:
  - name: shoulder_external_rotation
    axis: "humerus x (its long axis), last of Ry(q2) Rz(q3) Rx(q1)"
    positive: "external rotation"
    thesis: "1 shoulder internal/external rotation (humerus x)"
    range_deg: [-70, 90]          # internal 70, external 90
    range_source: "AAOS 1965 (Norkin & White 2016, App. A): internal rotation 70, external 90; the thesis gives no number"
  - name: shoulder_extension
    axis: "trunk y, first of the sequence"
    positive: "extension: arm from forward (0) down to hanging (+90 deg) and behind"
    thesis: "2 shoulder flexion/extension (y); q2 = +90 deg is the arm hanging"
    range_deg: [-90, 150]         # flexion 180 from hanging -> 90 - 180; extension 60 -> 90 + 60
    range_source: "AAOS 1965 (Norkin & White 2016, App. A): flexion 180, extension 60; the thesis gives no number"
  - name: shoulder_adduction
    axis: "z of the trunk frame turned by q2"
    positive: "adduction (toward the body midline); abduction is negative"
    thesis: "3 shoulder abduction/adduction (z)"
    range_deg: [-80, 45]          # abduction (capped, see above); cross-body adduction 45
    range_source: "AAOS 1965 (Norkin & White 2016, App. A): abduction 180, capped at 80 (model); adduction 45; the thesis gives no number"
  - name: elbow_extension
    axis: "humerus y through the elbow centre"
    positive: "extension; 0 = straight, flexion negative"
    thesis: "4 elbow flexion/extension (ulna y about the elbow centre); flexion is negative"
    range_deg: [-150, 0]          # flexion 150
    range_source: "AAOS 1965 (Norkin & White 2016, App. A): flexion 150; the thesis gives no number"
  - name: forearm_pronation
    axis: "ulna-frame line from the distal ulna (L_f,+d,0) to the radial head (0,-d,0)"
    positive: "pronation; 0 = palm up (fully supinated)"
    thesis: "5 forearm pronation/supination (radius about the radial-head/distal-ulna axis)"
    range_deg: [0, 170]           # 0 = palm up (supinated 90 from neutral), neutral 90, pronation 80
    range_source: "AAOS 1965 (Norkin & White 2016, App. A): pronation 80, supination 80, capped at 90 (q5 = 0); the thesis gives no number"
  - name: wrist_ulnar_deviation
    axis: "radius z through the wrist centre"
    positive: "ulnar deviation; radial deviation negative"
    thesis: "6 wrist radial/ulnar deviation (z)"
    range_deg: [-15, 45]          # radial (abduction of the hand) 15, ulnar (adduction) 45
    range_source: "Thesis 2.1.2: abduction and adduction of the hand approximately 15 and 45 deg"
  - name: wrist_extension
    axis: "y of the radius frame turned by q6, through the wrist centre"
    positive: "extension; flexion negative"
    thesis: "7 wrist flexion/extension (y); flexion is negative"
    range_deg: [-85, 85]          # flexion 85, extension 85
    range_source: "Thesis 2.1.2: flexion and extension of the hand approximately 85 deg in either direction"
