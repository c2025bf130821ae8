"""``python -m jaxbc``: see :mod:`jaxbc.cli`."""

import sys

from .cli import main

sys.exit(main())
