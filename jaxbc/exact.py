"""Exact effective specularity coefficient, rigid-body law, planar step (Eq. 39–41).

Public namespace; the implementation is in `jaxbc._src.methods.exact`.
"""

from jaxbc._src.methods.exact import (
    phi_prime_exact,
    phi_prime_exact_and_partials,
)

__all__ = [
    "phi_prime_exact",
    "phi_prime_exact_and_partials",
]
