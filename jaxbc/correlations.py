"""The paper's working expressions for `phi'` (Eq. 42 = A5, Eq. 43, Eq. 44) and MFiX's form.

Public namespace; the implementation is in `jaxbc._src.methods.correlations`.
"""

from jaxbc._src.methods.correlations import (
    EQ44_COEFFICIENTS,
    MFIX_LINEAR_SLOPE,
    phi0_eq44,
    phi_prime_fit,
    phi_prime_series,
)

__all__ = [
    "EQ44_COEFFICIENTS",
    "MFIX_LINEAR_SLOPE",
    "phi0_eq44",
    "phi_prime_fit",
    "phi_prime_series",
]
