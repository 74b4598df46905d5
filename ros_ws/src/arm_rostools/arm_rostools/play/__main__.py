"""``python -m arm_rostools.play --ros-args -p bag:=BAG [-p NAME:=VALUE ...]``: the player."""

import sys

from .node import main

sys.exit(main())
