# The 7 minimal coordinates, in the thesis order of section 3.1.1, with their physiological
# ranges of motion. Names state the direction of a positive rotation (right arm; the left arm
# is its mirror, so the same name means the same anatomical motion).
#
# Ranges: active ranges of motion of adult males as tabulated by the American Academy of
# Orthopaedic Surgeons (AAOS, "Joint Motion: Method of Measuring and Recording", 1965) and
# reproduced in Norkin C.C., White D.J., "Measurement of Joint Motion: A Guide to Goniometry",
# 5th ed., F.A. Davis, 2016, Appendix A: shoulder flexion 180, extension 60, abduction 180,
# internal rotation 70, external rotation 90; elbow flexion 150; forearm pronation 80,
# supination 80; wrist flexion 80, extension 70, radial deviation 20, ulnar deviation 30 (deg).
# Converted to this model's coordinates (q = 0 is the thesis reference posture: every bone
# anterior, palm up, i.e. the forearm fully supinated). Two model limits are tighter than
# anatomy: glenohumeral abduction is capped at 80 deg, below the coordinate singularity of the
# shoulder Cardan sequence at |q3| = 90 deg (and scapular motion, which supplies the rest of
# anatomical abduction, is not modelled); supination from neutral is capped at 90 deg
# (q5 = 0, the reference posture, palm up).
source: "AAOS 1965 via Norkin & White 2016, Appendix A; mapping to model coordinates in comments"
joints:
  - name: shoulder_external_rotation
    axis: "humerus x (its long axis), last of Ry(q2) Rz(q3) Rx(q1)"
    positive: "external rotation"
    thesis: "1 shoulder internal/external rotation (humerus x)"
    range_deg: [-70, 90]          # internal 70, external 90
  - name: shoulder_extension
    axis: "trunk y, first of the sequence"
    positive: "extension: arm from forward (0) down to hanging (+90 deg) and behind"
    thesis: "2 shoulder flexion/extension (y); q2 = +90 deg is the arm hanging"
    range_deg: [-90, 150]         # flexion 180 from hanging -> 90 - 180; extension 60 -> 90 + 60
  - name: shoulder_adduction
    axis: "z of the trunk frame turned by q2"
    positive: "adduction (toward the body midline); abduction is negative"
    thesis: "3 shoulder abduction/adduction (z)"
    range_deg: [-80, 45]          # abduction (capped, see above); cross-body adduction 45
  - name: elbow_extension
    axis: "humerus y through the elbow centre"
    positive: "extension; 0 = straight, flexion negative"
    thesis: "4 elbow flexion/extension (ulna y about the elbow centre); flexion is negative"
    range_deg: [-150, 0]          # flexion 150
  - name: forearm_pronation
    axis: "ulna-frame line from the distal ulna (L_f,+d,0) to the radial head (0,-d,0)"
    positive: "pronation; 0 = palm up (fully supinated)"
    thesis: "5 forearm pronation/supination (radius about the radial-head/distal-ulna axis)"
    range_deg: [0, 170]           # 0 = palm up (supinated 90 from neutral), neutral 90, pronation 80
  - name: wrist_ulnar_deviation
    axis: "radius z through the wrist centre"
    positive: "ulnar deviation; radial deviation negative"
    thesis: "6 wrist radial/ulnar deviation (z)"
    range_deg: [-20, 30]          # radial 20, ulnar 30
  - name: wrist_extension
    axis: "y of the radius frame turned by q6, through the wrist centre"
    positive: "extension; flexion negative"
    thesis: "7 wrist flexion/extension (y); flexion is negative"
    range_deg: [-80, 70]          # flexion 80, extension 70
