"""Methods for the effective specularity coefficient ``phi'(r, k)``, as objects.

Public namespace; the implementation is in ``jaxbc._src.methods.base``.
"""

from jaxbc._src.methods.base import (
    KINEMATICS,
    METHOD_NAMES,
    Exact,
    Fit,
    Method,
    Quadrature,
    Series,
    Surrogate,
    as_method,
    auto_method,
)

__all__ = [
    "KINEMATICS",
    "METHOD_NAMES",
    "Exact",
    "Fit",
    "Method",
    "Quadrature",
    "Series",
    "Surrogate",
    "as_method",
    "auto_method",
]
