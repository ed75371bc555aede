"""``python -m cvxupdate``: the same as the ``cvxupdate`` command."""

import sys

from .cli import main

sys.exit(main())
