"""Johnson–Jackson wall conditions (Eq. 27–31) and Jenkins' limits (Eq. 47–48).

Public namespace; the implementation is in `jaxbc._src.boundary`.
"""

from jaxbc._src.boundary import (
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

__all__ = [
    "bagnold_g0",
    "collisional_wall_stress",
    "energy_flux_residual",
    "granular_energy_flux",
    "jenkins_no_sliding_ratio",
    "jenkins_sliding_ratio",
    "normalised_stress_ratio",
    "slip_residual",
    "stress_ratio",
    "wall_dissipation",
]
