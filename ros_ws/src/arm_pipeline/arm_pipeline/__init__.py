"""Contracts of the pilot-arm pipeline, shared by every stage and by the assembly.

- :mod:`.topics`: topic names and the message type each carries;
- :mod:`.qos`: the pipeline QoS (reliable, deep) as a bag profile and as an rclpy profile;
- :mod:`.stamps`: ``builtin_interfaces/Time`` <-> integer nanoseconds;
- :mod:`.codecs`: the encode/decode pair of every per-sample topic;
- :mod:`.diagnostics`, :mod:`.markers`: builders (and the diagnostics reader);
- :mod:`.stage`: the ROS-free stage protocol (bytes in, bytes out) and its counters;
- :mod:`.node`: the one node base every stage runs in.

No stage imports another stage: each reads its input through these codecs.
"""
