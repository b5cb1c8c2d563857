"""``python -m kinesym``."""

import sys

from kinesym.cli import main

sys.exit(main())
