"""``python -m jaxbc``: see :mod:`jaxbc.apps.cli`."""

import sys

from .apps.cli import main

sys.exit(main())
