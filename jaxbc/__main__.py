"""`python -m jaxbc`: see `jaxbc.apps.cli`."""

import sys

from .apps.cli import main

sys.exit(main())
