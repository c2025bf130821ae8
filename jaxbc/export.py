"""Export working expressions for codes that cannot call JAX: JSON, C and Fortran snippets.

Public namespace; the implementation is in ``jaxbc._src.fitting.export``.
"""

from jaxbc._src.fitting.export import (
    eq44_c,
    eq44_fortran,
    mfix_phip0,
    surrogate_c,
    surrogate_fortran,
    to_json,
)
from jaxbc._src.fitting.wall_export import (
    wall_c,
    wall_fortran,
    write_wall_c,
    write_wall_fortran,
)

__all__ = [
    "wall_c",
    "wall_fortran",
    "write_wall_c",
    "write_wall_fortran",
    "eq44_c",
    "eq44_fortran",
    "mfix_phip0",
    "surrogate_c",
    "surrogate_fortran",
    "to_json",
]
