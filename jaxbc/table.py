"""`python -m jaxbc.table [--json]`: see :mod:`jaxbc.apps.table` (= `python -m jaxbc table`)."""

import sys

from jaxbc.apps.table import compute, render

__all__ = ["compute", "main", "render"]


def main(argv=None) -> int:
    """`python -m jaxbc.table [--json]`, the same program as `python -m jaxbc table [--json]`."""
    from jaxbc.apps import table
    from jaxbc.apps.cli import main_of

    description = table.__doc__.splitlines()[0].replace("`", "")
    return main_of("table", "python -m jaxbc.table", description, argv)


if __name__ == "__main__":
    sys.exit(main())
