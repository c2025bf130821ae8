"""Methods for the effective specularity coefficient `phi'(r, k)`, as objects.

Public namespace; the implementation is in `jaxbc._src.methods.base` and
`jaxbc._src.methods.wall_model` (per-wall models) and `jaxbc._src.methods.montecarlo` (the Monte
Carlo estimate with its standard error).
"""

from jaxbc._src.kinematics import KINEMATICS
from jaxbc._src.methods.base import (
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
from jaxbc._src.methods.montecarlo import Estimate, MonteCarlo
from jaxbc._src.methods.wall_model import WallModel, wall_model

__all__ = [
    "KINEMATICS",
    "METHOD_NAMES",
    "Estimate",
    "Exact",
    "Fit",
    "Method",
    "MonteCarlo",
    "Quadrature",
    "Series",
    "Surrogate",
    "WallModel",
    "as_method",
    "auto_method",
    "wall_model",
]
