"""Launch descriptions of the pipeline (``arm launch arm_bringup.launch.pipeline ...``): the
graphs :mod:`arm_bringup.live` and :mod:`arm_bringup.testing` start, as ROS 2 packages ship
their ``launch/*.launch.py``."""
