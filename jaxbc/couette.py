"""Steady granular plane Couette flow between Johnson–Jackson walls.

Public namespace; the implementation is in `jaxbc._src.solvers`: `couette` (discretisation
and API), `closures` (Lun et al. 1984), `walls` (:class:`Wall` and its terms), `newton`
(Newton's method), `driver` (the one solve of every scene, its solution base `Solution` and
the error class `ConvergenceError`), `results` (the result codes), `banded` and `compile`.
"""

from jaxbc._src.solvers.closures import (
    Material,
    conductivity,
    dissipation_rate,
    radial_distribution,
    shear_viscosity,
    solids_pressure,
)
from jaxbc._src.solvers.couette import (
    CouetteConvergenceError,
    CouetteFlow,
    CouetteSolution,
    Wall,
    energy_budget,
    solve_couette,
)
from jaxbc._src.solvers.driver import ConvergenceError, Solution
from jaxbc._src.solvers.results import RESULTS

__all__ = [
    "RESULTS",
    "ConvergenceError",
    "CouetteConvergenceError",
    "CouetteFlow",
    "CouetteSolution",
    "Material",
    "Solution",
    "Wall",
    "conductivity",
    "dissipation_rate",
    "energy_budget",
    "radial_distribution",
    "shear_viscosity",
    "solids_pressure",
    "solve_couette",
]
