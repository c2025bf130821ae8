"""Steady granular plane Couette flow between Johnson–Jackson walls.

Public namespace; the implementation is in ``jaxbc._src.solvers.couette``.
"""

from jaxbc._src.solvers.couette import (
    CouetteConvergenceError,
    CouetteFlow,
    CouetteSolution,
    Material,
    Wall,
    conductivity,
    dissipation_rate,
    energy_budget,
    radial_distribution,
    shear_viscosity,
    solids_pressure,
    solve_couette,
)

__all__ = [
    "CouetteConvergenceError",
    "CouetteFlow",
    "CouetteSolution",
    "Material",
    "Wall",
    "conductivity",
    "dissipation_rate",
    "energy_budget",
    "radial_distribution",
    "shear_viscosity",
    "solids_pressure",
    "solve_couette",
]
