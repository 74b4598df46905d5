"""Reports: figures and tables of the validation studies and runs (matplotlib, no screen)."""
