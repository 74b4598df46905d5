"""``python -m arm_rostools.daemon --domain-id N [--idle-timeout S]``: the discovery daemon of
one ROS domain (what `arm daemon start` and the first inspection command start)."""

import sys

from ..cli.daemon import daemon_process_main

sys.exit(daemon_process_main())
