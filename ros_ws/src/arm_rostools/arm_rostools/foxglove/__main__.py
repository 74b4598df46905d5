"""``python -m arm_rostools.foxglove [TOPIC[:TYPE] ...] [--all] [--port P] [--host H]``: the
Foxglove bridge (the command line is :mod:`arm_rostools.cli.foxglove`'s)."""

import sys

from ..cli.foxglove import main

sys.exit(main())
