"""``python -m kinematics``: the ``kinematics`` command line."""

import sys

from .cli.main import main

sys.exit(main())
