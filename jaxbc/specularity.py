"""Specularity coefficients: effective ``phi'(r, k)`` (Eq. 39–44), ``phi`` with spin (Eq. 45–46).

Public namespace; the implementation is in ``jaxbc._src.methods.specularity``.
"""

from jaxbc._src.methods.specularity import (
    effective_specularity,
    normalised_slip,
    specularity,
    specularity_times_slip,
)

__all__ = [
    "effective_specularity",
    "normalised_slip",
    "specularity",
    "specularity_times_slip",
]
