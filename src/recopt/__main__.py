"""``python -m recopt``."""

import sys

from recopt.cli import main

sys.exit(main())
