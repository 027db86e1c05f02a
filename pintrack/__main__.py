"""``python -m pintrack``: the command line."""

import sys

from pintrack.cli import main

sys.exit(main())
