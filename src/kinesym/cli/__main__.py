"""``python -m kinesym.cli``."""

import sys

from kinesym.cli import main

sys.exit(main())
