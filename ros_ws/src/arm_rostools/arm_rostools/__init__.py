"""Generic ROS 2 tooling the Jazzy wheels lack, split the way rosbag2, launch, launch_testing
and ros2cli split theirs (nothing here knows the pilot-arm pipeline):

- :mod:`.bags`: rosbag2-compatible MCAP storage, reader/writer, reindex, verify, info;
- :mod:`.play`, :mod:`.record`: ``ros2 bag play`` / ``ros2 bag record``;
- :mod:`.launcher`: graph description, supervision, node processes;
- :mod:`.testing`: the launch-testing harness (test code only: production never imports it);
- :mod:`.inspect_tools`: ``ros2 topic`` / ``ros2 node``;
- :mod:`.cli`: the verbs (``bag``, ``play``, ``record``, ``launch``, ``topic``, ``node``) a front
  end registers;
- :mod:`.cdr`, :mod:`.msgtypes`, :mod:`.ros_env`, :mod:`.atomic`: serialization, message types,
  domain coordination, atomic files.
"""
