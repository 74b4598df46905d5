"""Intrinsic impedance of the pilot's arm (thesis chapter 4): the frozen-dynamics linearisation
at the joints, at the hand and at the collective lever (:mod:`.linearisation`, over the compiled
:mod:`.kernels`)."""
