"""The stepper study (thesis 3.6.2): its :mod:`.files`; the numbers are
:mod:`arm_dynamics.stepper`'s."""
