"""`python -m jaxbc.table [--json]`: see :mod:`jaxbc.apps.table` (= `python -m jaxbc table`)."""

import sys

from jaxbc.apps.table import compute, main, render

__all__ = ["compute", "main", "render"]

if __name__ == "__main__":
    sys.exit(main())
