"""jaxbc: Johnson–Jackson wall boundary conditions for granular flows, in JAX.

The specularity coefficient is derived from particle–wall collision physics
(Li & Benyahia, AIChE J. 58 (2012) 2058–2068) instead of guessed. Every public function is
jit-able, vmap-able and differentiable, and follows the dtype of its inputs.
"""

from . import (
    boundary,
    collision,
    correlations,
    couette,
    exact,
    export,
    fit,
    methods,
    montecarlo,
    quadrature,
    riser,
    special,
    surrogate,
)
from ._src.methods.coefficient import (
    effective_specularity,
    normalised_slip,
    specularity,
    specularity_times_slip,
)
from .boundary import (
    bagnold_g0,
    collisional_wall_stress,
    energy_flux_residual,
    granular_energy_flux,
    jenkins_no_sliding_ratio,
    jenkins_sliding_ratio,
    normalised_stress_ratio,
    slip_residual,
    stress_ratio,
    wall_dissipation,
)
from .collision import CollisionLaw, RigidBody, WuEtAl, k_parameter, resolve_law
from .correlations import EQ44_COEFFICIENTS, phi0_eq44
from .couette import CouetteFlow, CouetteSolution, Material, Wall, solve_couette
from .methods import Exact, Fit, Method, Quadrature, Series, Surrogate, WallModel, wall_model
from .montecarlo import effective_specularity_mc
from .quadrature import phi_prime_quadrature

__version__ = "0.1.0"

__all__ = [
    "Exact",
    "Fit",
    "Method",
    "Quadrature",
    "Series",
    "Surrogate",
    "WallModel",
    "wall_model",
    "methods",
    "normalised_slip",
    "resolve_law",
    "CouetteFlow",
    "CouetteSolution",
    "Material",
    "Wall",
    "couette",
    "effective_specularity_mc",
    "montecarlo",
    "phi_prime_quadrature",
    "quadrature",
    "riser",
    "solve_couette",
    "CollisionLaw",
    "EQ44_COEFFICIENTS",
    "RigidBody",
    "WuEtAl",
    "bagnold_g0",
    "boundary",
    "collision",
    "collisional_wall_stress",
    "correlations",
    "effective_specularity",
    "energy_flux_residual",
    "exact",
    "export",
    "fit",
    "granular_energy_flux",
    "jenkins_no_sliding_ratio",
    "jenkins_sliding_ratio",
    "k_parameter",
    "normalised_stress_ratio",
    "phi0_eq44",
    "slip_residual",
    "special",
    "specularity",
    "specularity_times_slip",
    "stress_ratio",
    "surrogate",
    "wall_dissipation",
]
