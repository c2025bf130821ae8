"""jaxbc: Johnson–Jackson wall boundary conditions for granular flows, in JAX.

The specularity coefficient is derived from particle–wall collision physics
(Li & Benyahia, AIChE J. 58 (2012) 2058–2068) instead of guessed. Every public function is
jit-able, vmap-able and differentiable, and follows the dtype of its inputs.
"""

# Submodules and names load on first use (PEP 562), so that `python -m jaxbc` checks its
# arguments without importing JAX. The imports under TYPE_CHECKING are the same names, for
# type checkers and the documentation generator.

from __future__ import annotations

from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from . import (
        boundary,
        collision,
        correlations,
        couette,
        duct,
        exact,
        export,
        fit,
        methods,
        quadrature,
        riser,
        special,
        surrogate,
    )
    from ._src.cache import enable_compilation_cache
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
    from .collision import (
        CollisionLaw,
        RigidBody,
        WuEtAl,
        k_parameter,
        resolve_law,
    )
    from .correlations import (
        EQ44_COEFFICIENTS,
        phi0_eq44,
    )
    from .couette import (
        CouetteFlow,
        CouetteSolution,
        Material,
        Wall,
        solve_couette,
    )
    from .methods import (
        Exact,
        Fit,
        Method,
        MonteCarlo,
        Quadrature,
        Series,
        Surrogate,
        WallModel,
        wall_model,
    )
    from .quadrature import (
        phi_prime_quadrature,
    )

__version__ = "0.1.0"

__all__ = [
    "Exact",
    "Fit",
    "Method",
    "MonteCarlo",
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
    "duct",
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
    "enable_compilation_cache",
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

_SUBMODULES = frozenset(
    {
        "boundary",
        "collision",
        "correlations",
        "couette",
        "duct",
        "exact",
        "export",
        "fit",
        "methods",
        "quadrature",
        "riser",
        "special",
        "surrogate",
    }
)

_ATTRIBUTES = {
    "enable_compilation_cache": "jaxbc._src.cache",
    "effective_specularity": "jaxbc._src.methods.coefficient",
    "normalised_slip": "jaxbc._src.methods.coefficient",
    "specularity": "jaxbc._src.methods.coefficient",
    "specularity_times_slip": "jaxbc._src.methods.coefficient",
    "bagnold_g0": "jaxbc.boundary",
    "collisional_wall_stress": "jaxbc.boundary",
    "energy_flux_residual": "jaxbc.boundary",
    "granular_energy_flux": "jaxbc.boundary",
    "jenkins_no_sliding_ratio": "jaxbc.boundary",
    "jenkins_sliding_ratio": "jaxbc.boundary",
    "normalised_stress_ratio": "jaxbc.boundary",
    "slip_residual": "jaxbc.boundary",
    "stress_ratio": "jaxbc.boundary",
    "wall_dissipation": "jaxbc.boundary",
    "CollisionLaw": "jaxbc.collision",
    "RigidBody": "jaxbc.collision",
    "WuEtAl": "jaxbc.collision",
    "k_parameter": "jaxbc.collision",
    "resolve_law": "jaxbc.collision",
    "EQ44_COEFFICIENTS": "jaxbc.correlations",
    "phi0_eq44": "jaxbc.correlations",
    "CouetteFlow": "jaxbc.couette",
    "CouetteSolution": "jaxbc.couette",
    "Material": "jaxbc.couette",
    "Wall": "jaxbc.couette",
    "solve_couette": "jaxbc.couette",
    "Exact": "jaxbc.methods",
    "Fit": "jaxbc.methods",
    "Method": "jaxbc.methods",
    "MonteCarlo": "jaxbc.methods",
    "Quadrature": "jaxbc.methods",
    "Series": "jaxbc.methods",
    "Surrogate": "jaxbc.methods",
    "WallModel": "jaxbc.methods",
    "wall_model": "jaxbc.methods",
    "phi_prime_quadrature": "jaxbc.quadrature",
}


def __getattr__(name: str):
    import importlib

    if name in _SUBMODULES:
        value = importlib.import_module(f"{__name__}.{name}")
    elif name in _ATTRIBUTES:
        value = getattr(importlib.import_module(_ATTRIBUTES[name]), name)
    else:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    globals()[name] = value  # later lookups skip this function
    return value


def __dir__() -> list[str]:
    # the public names and the module's own dunders, not the helpers of this file
    return sorted(set(__all__) | {n for n in globals() if n.startswith("__")})


del TYPE_CHECKING, annotations  # typing helpers of this file, not part of the namespace
