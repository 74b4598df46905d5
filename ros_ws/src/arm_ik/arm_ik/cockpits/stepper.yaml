# Stepper of the thesis' activation validation (section 3.6.2, after Huang et al.): right arm.
# Cockpit frame = world (REP 103), origin at the right shoulder centre.
name: stepper
description: >-
  Stepper handlebar held with the right hand, palm toward the medial plane: grip 350 mm
  anterior of the shoulder, 100 mm lateral, at shoulder height; 1200 mm bar hinged about an
  axis parallel to y, 1200 mm below the grip; driven +-8 deg at 1.25 Hz (thesis 3.6.2).
side: right
shoulder_m: [0.0, 0.0, 0.0]
trunk_pitch_deg: 0.0
pivot_m: [0.35, -0.10, -1.2]
radius_m: 1.2
# The bar points up from the hinge; positive lever angle tilts it backward (grip toward the
# body) since the rotation is -angle about +y.
lever_direction: [0.0, 0.0, 1.0]
reference_angle_deg: 0.0
travel_deg: 16.0
# Palm toward the medial plane (+y for the right arm), fingers around the vertical bar
# (hand y along the bar, pointing down: thumb up).
hand_y_at_zero: [0.0, 0.0, -1.0]
hand_z_at_zero: [0.0, 1.0, 0.0]
