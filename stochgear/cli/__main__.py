"""``python -m stochgear.cli``: the command line."""

import sys

from stochgear.cli import main

sys.exit(main())
