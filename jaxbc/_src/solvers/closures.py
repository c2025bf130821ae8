r"""Kinetic-theory closures of a granular material (Lun et al. 1984, MFiX's ``LUN_1984``).

Lun, Savage, Jeffrey & Chepurniy, J. Fluid Mech. 140 (1984) 223–256, in the form MFiX uses for
``KT_TYPE = LUN_1984``; ``eta = (1 + e)/2``, ``g0`` the radial distribution::

    P       = rho_p alpha Theta (1 + 4 eta alpha g0)
    mu_s    = ((2 + a)/3) [ mu* / (eta (2 - eta) g0) (1 + 8/5 eta alpha g0)
                            (1 + 8/5 eta (3 eta - 2) alpha g0) + 3/5 eta mu_b ]
              mu* = (5/96) rho_p d_p sqrt(pi Theta),   mu_b = (256/(5 pi)) mu* alpha^2 g0
    kappa   = kappa* [ (1/g0 + 12/5 eta alpha)(1 + 12/5 eta^2 (4 eta - 3) alpha g0)
                       + 64/(25 pi) (41 - 33 eta) (eta alpha)^2 g0 ]
              kappa* = 75 rho_p d_p sqrt(pi Theta) / (48 eta (41 - 33 eta))
    gamma   = 12 (1 - e^2) rho_p alpha^2 g0 Theta^(3/2) / (sqrt(pi) d_p)

``a`` is MFiX's constant ``ALPHA = 1.6`` (:attr:`Material.lun_alpha`; ``1`` recovers the original
theory). ``g0`` is Bagnold's ``1/(1 - (alpha/alpha_max)^(1/3))`` as in Eq. 27 (default; the one
implementation, :func:`jaxbc.bagnold_g0`) or Carnahan–Starling ``(1 - alpha/2)/(1 - alpha)^3``.
Nothing here depends on a flow geometry: every solver shares these closures.
"""

from __future__ import annotations

import math
from typing import Any

import jax
import jax.numpy as jnp

from jaxbc._src.boundary import bagnold_g0
from jaxbc._src.domain import check_choice
from jaxbc._src.pytree import pytree

__all__ = [
    "RADIAL",
    "Material",
    "conductivity",
    "dissipation_rate",
    "radial_distribution",
    "shear_viscosity",
    "solids_pressure",
]

RADIAL = ("bagnold", "carnahan_starling")
_SQRT_PI = math.sqrt(math.pi)


@pytree(meta=("radial",))
class Material:
    """Particle properties for the bulk closures.

    Parameters
    ----------
    e : float
        Particle–particle restitution coefficient, ``0 < e <= 1``.
    d_p : float
        Particle diameter, m.
    rho_p : float
        Particle density, kg/m^3.
    alpha_max : float
        Packing limit of the Bagnold radial distribution (Eq. 27), ``0 < alpha_max < 1``.
    lun_alpha : float
        MFiX's factor ``(2 + a)/3`` constant ``a`` in the shear viscosity (1.6 as in MFiX).
    radial : {"bagnold", "carnahan_starling"}
        Radial distribution ``g0`` (static).
    """

    e: Any = 0.9
    d_p: Any = 1e-3
    rho_p: Any = 2500.0
    alpha_max: Any = 0.65
    lun_alpha: Any = 1.6
    radial: str = "bagnold"

    def __post_init__(self):
        check_choice("radial", self.radial, RADIAL)


def radial_distribution(alpha, material: Material) -> jax.Array:
    """Radial distribution ``g0``: Bagnold (Eq. 27's factor) or Carnahan–Starling.

    Parameters
    ----------
    alpha : array_like
        Solids volume fraction, ``0 <= alpha < alpha_max`` (Bagnold) or ``< 1``.
    material : Material
        Supplies ``radial`` and, for Bagnold, ``alpha_max``.

    Returns
    -------
    jax.Array
        ``g0``, the shape of ``alpha``.

    Raises
    ------
    ValueError
        Bagnold only: concrete ``alpha < 0`` or ``alpha_max`` outside ``(0, 1]``
        (:func:`jaxbc.bagnold_g0`'s checks; traced values are not checked).
    """
    if material.radial == "bagnold":
        return bagnold_g0(alpha, material.alpha_max)
    alpha = jnp.asarray(alpha)
    return (1.0 - 0.5 * alpha) / (1.0 - alpha) ** 3


def solids_pressure(alpha, theta, material: Material) -> jax.Array:
    """Solids pressure ``P = rho_p alpha Theta (1 + 4 eta alpha g0)`` (Lun et al. 1984).

    Parameters
    ----------
    alpha, theta : array_like
        Volume fraction and granular temperature (m^2/s^2).
    material : Material
        Particle properties.

    Returns
    -------
    jax.Array
        ``P`` in Pa.
    """
    eta = 0.5 * (1.0 + material.e)
    g0 = radial_distribution(alpha, material)
    return material.rho_p * alpha * theta * (1.0 + 4.0 * eta * alpha * g0)


def shear_viscosity(alpha, theta, material: Material) -> jax.Array:
    """Shear viscosity ``mu_s`` of Lun et al. (1984) with MFiX's ``(2 + a)/3`` factor.

    Parameters
    ----------
    alpha, theta : array_like
        Volume fraction and granular temperature (m^2/s^2).
    material : Material
        Particle properties.

    Returns
    -------
    jax.Array
        ``mu_s`` in Pa s.
    """
    eta = 0.5 * (1.0 + material.e)
    g0 = radial_distribution(alpha, material)
    mu_star = (5.0 / 96.0) * material.rho_p * material.d_p * jnp.sqrt(math.pi * theta)
    mu_b = 256.0 / (5.0 * math.pi) * mu_star * alpha**2 * g0
    ag = alpha * g0
    kinetic = (
        mu_star
        / (eta * (2.0 - eta) * g0)
        * (1.0 + 1.6 * eta * ag)
        * (1.0 + 1.6 * eta * (3.0 * eta - 2.0) * ag)
    )
    return (2.0 + material.lun_alpha) / 3.0 * (kinetic + 0.6 * eta * mu_b)


def conductivity(alpha, theta, material: Material) -> jax.Array:
    """Conductivity of granular temperature ``kappa`` (Lun et al. 1984, MFiX form).

    Parameters
    ----------
    alpha, theta : array_like
        Volume fraction and granular temperature (m^2/s^2).
    material : Material
        Particle properties.

    Returns
    -------
    jax.Array
        ``kappa`` in kg/(m s).
    """
    eta = 0.5 * (1.0 + material.e)
    g0 = radial_distribution(alpha, material)
    k_star = (
        75.0
        * material.rho_p
        * material.d_p
        * jnp.sqrt(math.pi * theta)
        / (48.0 * eta * (41.0 - 33.0 * eta))
    )
    bracket = (1.0 / g0 + 2.4 * eta * alpha) * (
        1.0 + 2.4 * eta**2 * (4.0 * eta - 3.0) * alpha * g0
    ) + 64.0 / (25.0 * math.pi) * (41.0 - 33.0 * eta) * (eta * alpha) ** 2 * g0
    return k_star * bracket


def dissipation_rate(alpha, theta, material: Material) -> jax.Array:
    """Collisional dissipation ``gamma = 12 (1-e^2) rho_p alpha^2 g0 Theta^1.5/(sqrt(pi) d_p)``.

    Parameters
    ----------
    alpha, theta : array_like
        Volume fraction and granular temperature (m^2/s^2).
    material : Material
        Particle properties.

    Returns
    -------
    jax.Array
        ``gamma`` in W/m^3.
    """
    g0 = radial_distribution(alpha, material)
    return (
        12.0
        * (1.0 - material.e**2)
        * material.rho_p
        * alpha**2
        * g0
        * theta**1.5
        / (_SQRT_PI * material.d_p)
    )
