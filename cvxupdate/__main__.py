"""``python -m cvxupdate``: the same as the ``cvxupdate`` command."""

import sys

from .app import main

sys.exit(main())
