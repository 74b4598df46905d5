"""The thesis' figures the studies and the sweep page compare against (thesis 4.3.3-4.3.5)."""

from __future__ import annotations

#: The thesis' TLAM instant (4.3.4, Fig. 44) [s].
THESIS_TLAM_TIME_S = 27.5
#: "the mean value of the equivalent stiffness increasing up to 30 %" (4.3.4): tr K ratio 1.30.
THESIS_TLAM_STIFFNESS_GAIN = 1.30
#: "mean damping showing a 4 times higher mean value" (4.3.4).
THESIS_TLAM_DAMPING_GAIN = 4.0
#: Thesis 4.3.5: mean stiffness and damping differences against the mesomorph (fractions).
THESIS_BODY_TYPE_DIFFERENCES = {"endomorph": (0.10, 0.06), "ectomorph": (-0.05, -0.03)}
#: The thesis' mesomorph: the Table 14 pilot (170 cm, 70 kg), the preset ``collective_pilot``.
MESOMORPH = "collective_pilot"
#: The three pilots of Fig. 46, in the order the tables list them.
BODY_TYPES = ("ectomorph", MESOMORPH, "endomorph")
BODY_TYPE_NAMES = {"ectomorph": "ectomorph", MESOMORPH: "mesomorph", "endomorph": "endomorph"}
#: The frozen instants of thesis 4.3.3: every 5 s from t = 2.5 s [s].
FROZEN_FIRST_S, FROZEN_PERIOD_S = 2.5, 5.0
