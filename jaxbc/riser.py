"""Steady fully developed gas–solid flow up a vertical pipe with Johnson–Jackson walls.

Public namespace; the implementation is in `jaxbc._src.solvers.riser` (discretisation and
API), on the shared core: `closures` (Lun et al. 1984), `walls` (:class:`Wall`, the same
as the Couette solver's), `banded`, `newton`, `driver` (the one solve of every scene, the
solution base `Solution`, the error class `ConvergenceError`, the same as `jaxbc.couette`'s),
`results` and `compile`.
"""

from jaxbc._src.solvers.closures import Material
from jaxbc._src.solvers.driver import ConvergenceError, Solution
from jaxbc._src.solvers.results import RESULTS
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
    "ConvergenceError",
    "Gas",
    "Material",
    "RiserConvergenceError",
    "RiserFlow",
    "RiserSolution",
    "Solution",
    "Wall",
    "drag_coefficient",
    "riser_budgets",
    "solve_riser",
]
