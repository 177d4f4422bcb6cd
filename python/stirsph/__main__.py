"""``python -m stirsph``: the same as the ``stirsph`` command."""

import sys

from .cli import main

sys.exit(main())
