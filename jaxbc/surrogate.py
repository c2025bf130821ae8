"""A smooth surrogate working expression for `phi'(r, k)` (`method="surrogate"`).

Public namespace; the implementation is in `jaxbc._src.methods.surrogate`.
"""

from jaxbc._src.methods.surrogate import (
    FIT_CHAINS,
    SURROGATE_LAWS,
    fit_surrogate,
    fit_surrogate_shipped,
    load_surrogate,
    surrogate_errors,
    surrogate_from_params,
    surrogate_phi_prime,
    surrogate_record,
    surrogate_sample_points,
)

__all__ = [
    "FIT_CHAINS",
    "SURROGATE_LAWS",
    "fit_surrogate",
    "fit_surrogate_shipped",
    "load_surrogate",
    "surrogate_errors",
    "surrogate_from_params",
    "surrogate_phi_prime",
    "surrogate_record",
    "surrogate_sample_points",
]
