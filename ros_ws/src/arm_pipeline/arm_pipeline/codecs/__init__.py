"""Encode/decode pairs of the per-sample pipeline topics (ROS-free: message classes only).

Encoders return canonical CDR bytes (:func:`arm_rostools.cdr.serialize`: padding zeroed, no
tail), so the batch path and the live graph put the same bytes in their bags; decoders take
the bytes a raw subscription or a bag reader hands over and check the topic's contract.
"""
