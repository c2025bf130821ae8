"""Steady fully developed gas–solid upflow in a rectangular duct with Johnson–Jackson walls.

Public namespace; the implementation is in `jaxbc._src.solvers.duct` (discretisation and
API), a scene on the solvers' one driver with the riser's model (`Gas`, `Material`) and the
solvers' `Wall`, one for the `x` walls and one for the `y` walls, each wall face with its own
specularity.
"""

from jaxbc._src.solvers.closures import Material
from jaxbc._src.solvers.driver import ConvergenceError, Solution
from jaxbc._src.solvers.duct import (
    KRYLOV_FROM,
    LINEAR_SOLVERS,
    SECTIONS,
    DuctConvergenceError,
    DuctFlow,
    DuctSolution,
    duct_budgets,
    solve_duct,
)
from jaxbc._src.solvers.results import RESULTS
from jaxbc._src.solvers.riser import DRAG, Gas
from jaxbc._src.solvers.walls import Wall

__all__ = [
    "DRAG",
    "KRYLOV_FROM",
    "LINEAR_SOLVERS",
    "RESULTS",
    "SECTIONS",
    "ConvergenceError",
    "DuctConvergenceError",
    "DuctFlow",
    "DuctSolution",
    "Gas",
    "Material",
    "Solution",
    "Wall",
    "duct_budgets",
    "solve_duct",
]
