"""The body-type study (thesis 4.3.5, Fig. 46): :mod:`.compute` and :mod:`.files`."""
