"""``python -m arm_rostools.record [TOPICS...] [--all] [--regex R] -o DIR``: the recorder."""

import sys

from .node import main

sys.exit(main())
