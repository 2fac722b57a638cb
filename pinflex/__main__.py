"""``python -m pinflex``: the command line (:mod:`pinflex.app.cli`)."""

import sys

from .app.cli import main

sys.exit(main())
