"""``python -m arm_rostools.record [TOPICS...] [--all] [--regex R] -o DIR``: the recorder
process, which ends as soon as its bag is closed (``exit_process`` of
:func:`arm_rostools.record.node.record`). The command line is :mod:`arm_rostools.cli.record`'s."""

import sys

from ..cli.record import main

sys.exit(main(exit_process=True))
