"""Gradient fitting of working expressions for `phi'` (optax), and the refit of Eq. 44.

Public namespace; the implementation is in `jaxbc._src.fitting.fit`.
"""

from jaxbc._src.fitting.fit import (
    MINIMAX_SCHEDULE,
    Eq44Fit,
    FitResult,
    eq44_error_table,
    fit,
    max_relative_error,
    refit_eq44,
    require_float64,
    target_phi_prime,
)

__all__ = [
    "Eq44Fit",
    "FitResult",
    "MINIMAX_SCHEDULE",
    "eq44_error_table",
    "fit",
    "max_relative_error",
    "refit_eq44",
    "require_float64",
    "target_phi_prime",
]
