"""``python -m arm_bringup.cli ...`` = ``arm ...``."""

import sys

from .main import main

sys.exit(main())
