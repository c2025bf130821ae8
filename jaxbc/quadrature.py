"""Effective specularity coefficient by quadrature, any collision law (Eq. 35–41, docs/model.md).

Public namespace; the rules are in `jaxbc._src.methods.quadrature`.
"""

from jaxbc._src.methods.coefficient import phi_prime_quadrature
from jaxbc._src.methods.quadrature import (
    DEFAULT_NODES,
    QUADRATURE_SIZES,
    gauss_legendre,
    halfrange_gauss_hermite,
)

__all__ = [
    "DEFAULT_NODES",
    "QUADRATURE_SIZES",
    "gauss_legendre",
    "halfrange_gauss_hermite",
    "phi_prime_quadrature",
]
