"""Bringup of the pilot-arm impedance pipeline: CLI, bags, player, recorder, launcher, harness."""
