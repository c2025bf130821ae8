"""Speed versus error of the ways to compute phi'(r, k): a thin script over ``jaxbc.apps.bench``.

The benchmark lives in the package (:mod:`jaxbc.apps.bench`) so that ``python -m jaxbc bench``
works from an installed wheel; this script runs the same with the same options::

    python benchmarks/speed_vs_error.py [--quick] [--json] [--json-file PATH] [--png PATH]

Its functions are re-exported here for notebooks/speed_vs_error.ipynb.
"""

import sys

from jaxbc.apps.bench import (  # noqa: F401  (re-exported for the notebook)
    _fmt,
    _header,
    error_set,
    jax_row,
    law_set,
    owens_t_row,
    phi_numpy,
    plain_gh_row,
    quadax_row,
    scipy_quad_row,
)
from jaxbc.apps.cli import main as cli_main

if __name__ == "__main__":
    sys.exit(cli_main(["bench", *sys.argv[1:]]))
