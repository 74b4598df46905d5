"""Inverse dynamics and muscle activation of the pilot's arm (thesis 3.4-3.5) and the maths of
the thesis' validation studies (3.6). Every algorithm is a ROS-free numpy module; nodes are thin
adapters. No module here writes files: the studies' files are ``arm_bringup.studies``'.

Modules:
    max_moments: the "maximum isometric joint moments" validation study (thesis 3.6.1).
    stepper: the stepper validation study (thesis 3.6.2).
"""
