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

__all__ = [
    "eq44_c",
    "eq44_fortran",
    "mfix_phip0",
    "surrogate_c",
    "surrogate_fortran",
    "to_json",
]
