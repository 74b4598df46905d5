"""The TLAM study (thesis 4.3.4, Figs. 44-45): :mod:`.compute` and :mod:`.files`."""
