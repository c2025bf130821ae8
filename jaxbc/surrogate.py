"""A smooth surrogate working expression for `phi'(r, k)` (`method="surrogate"`).

Public namespace; the expression is in `jaxbc._src.methods.surrogate`, its fitting in
`jaxbc._src.fitting.surrogate_fit`.
"""

from jaxbc._src.fitting.surrogate_fit import (
    FIT_CHAINS,
    fit_surrogate,
    fit_surrogate_shipped,
    surrogate_errors,
    surrogate_record,
    surrogate_sample_points,
)
from jaxbc._src.methods.surrogate import (
    SURROGATE_LAWS,
    load_surrogate,
    surrogate_from_params,
    surrogate_phi_prime,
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
