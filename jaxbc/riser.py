"""Steady fully developed gas–solid flow up a vertical pipe with Johnson–Jackson walls.

Public namespace; the implementation is in `jaxbc._src.solvers.riser` (discretisation and
API), on the shared core: `closures` (Lun et al. 1984), `walls` (:class:`Wall`, the same
as the Couette solver's), `banded`, `newton` and `compile`.
"""

from jaxbc._src.solvers.closures import Material
from jaxbc._src.solvers.newton import RESULTS
from jaxbc._src.solvers.riser import (
    DRAG,
    Gas,
    RiserConvergenceError,
    RiserFlow,
    RiserSolution,
    drag_coefficient,
    riser_budgets,
    solve_riser,
)
from jaxbc._src.solvers.walls import Wall

__all__ = [
    "DRAG",
    "RESULTS",
    "Gas",
    "Material",
    "RiserConvergenceError",
    "RiserFlow",
    "RiserSolution",
    "Wall",
    "drag_coefficient",
    "riser_budgets",
    "solve_riser",
]
