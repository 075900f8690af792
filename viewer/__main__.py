"""``python -m viewer``."""

import sys

from .app import main

sys.exit(main())
