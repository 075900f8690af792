"""``python -m kinematics``: the ``kinematics`` command line."""

import sys

from .cli import main

sys.exit(main())
