"""Redundant inverse kinematics at position, velocity and acceleration level (thesis 3.1-3.3)."""
