"""The maximum isometric joint moments study (thesis 3.6.1): its :mod:`.files`; the numbers
are :mod:`arm_dynamics.max_moments`'s."""
