r"""Kinetic-theory closures of a granular material (Lun et al. 1984, MFiX's `LUN_1984`).

Lun, Savage, Jeffrey & Chepurniy, J. Fluid Mech. 140 (1984) 223–256, in the form MFiX uses for
`KT_TYPE = LUN_1984`; `eta = (1 + e)/2`, `g0` the radial distribution::

    P       = rho_p alpha Theta (1 + 4 eta alpha g0)
    mu_s    = ((2 + a)/3) [ mu* / (eta (2 - eta) g0) (1 + 8/5 eta alpha g0)
                            (1 + 8/5 eta (3 eta - 2) alpha g0) + 3/5 eta mu_b ]
              mu* = (5/96) rho_p d_p sqrt(pi Theta),   mu_b = (256/(5 pi)) mu* alpha^2 g0
    kappa   = kappa* [ (1/g0 + 12/5 eta alpha)(1 + 12/5 eta^2 (4 eta - 3) alpha g0)
                       + 64/(25 pi) (41 - 33 eta) (eta alpha)^2 g0 ]
              kappa* = 75 rho_p d_p sqrt(pi Theta) / (48 eta (41 - 33 eta))
    gamma   = 12 (1 - e^2) rho_p alpha^2 g0 Theta^(3/2) / (sqrt(pi) d_p)

`a` is MFiX's constant `ALPHA = 1.6` (:attr:`Material.lun_alpha`; `1` recovers the original
theory). `g0` is Bagnold's `1/(1 - (alpha/alpha_max)^(1/3))` as in Eq. 27 (default; the one
implementation, :func:`jaxbc.bagnold_g0`) or Carnahan–Starling `(1 - alpha/2)/(1 - alpha)^3`.
Nothing here depends on a flow geometry: every solver shares these closures.

They are written in `alpha g0` and `1/g0`, not `alpha * g0`: with Bagnold's `g0` the
derivative `d g0/d alpha` is infinite at `alpha = 0` while that of `alpha g0` is 1, so `P` and
`gamma` have finite derivatives in `alpha` at 0 (`dP/dalpha = rho_p Theta`, `dgamma/dalpha =
0`). `mu_s` and `kappa` carry `1/g0 = 1 - (alpha/alpha_max)^(1/3)`: with Bagnold's `g0` their
true derivative in `alpha` at 0 is `-inf`, and that is what `grad` gives (finite for
Carnahan–Starling, and for Bagnold at every `alpha > 0`; XLA flushes subnormal `alpha` to 0).
"""

from __future__ import annotations

import math
from typing import Any, NamedTuple

import jax
import jax.numpy as jnp
from jax.typing import ArrayLike

from jaxbc._src.boundary import bagnold_contact, bagnold_g0, bagnold_terms
from jaxbc._src.domain import as_float, check_arrays, check_choice, check_range, nan_where
from jaxbc._src.pytree import pytree

__all__ = [
    "RADIAL",
    "LunClosures",
    "Material",
    "conductivity",
    "dissipation_rate",
    "lun_closures",
    "radial_distribution",
    "shear_viscosity",
    "solids_pressure",
]

RADIAL = ("bagnold", "carnahan_starling")
_SQRT_PI = math.sqrt(math.pi)


@pytree(meta=("radial",))
class Material:
    """Particle properties for the bulk closures.

    A frozen dataclass registered as a JAX pytree: every field but `radial` is a leaf
    (traced, differentiable, vmappable; a scalar or an array that broadcasts with the
    closures' `alpha` and `theta`). Only `radial` is checked here; the ranges below are
    checked (concrete values) by :func:`jaxbc.couette.solve_couette`, not by the closures.

    Parameters
    ----------
    e : float or array_like
        Particle–particle restitution coefficient, `0 < e <= 1`.
    d_p : float or array_like
        Particle diameter, m, `> 0` (`d_p <= H/2` in :func:`~jaxbc.couette.solve_couette`).
    rho_p : float or array_like
        Particle density, kg/m^3, `> 0`.
    alpha_max : float or array_like
        Packing limit of the Bagnold radial distribution (Eq. 27), `0 < alpha_max < 1`; also
        the `alpha_max` of the wall terms (Eq. 29–30), with either `radial`.
    lun_alpha : float or array_like
        MFiX's factor `(2 + a)/3` constant `a >= 0` in the shear viscosity (1.6 as in MFiX;
        1 recovers Lun et al. 1984).
    radial : {"bagnold", "carnahan_starling"}
        Radial distribution `g0` (static).

    Raises
    ------
    ValueError
        For an unknown `radial`.
    """

    e: Any = 0.9
    d_p: Any = 1e-3
    rho_p: Any = 2500.0
    alpha_max: Any = 0.65
    lun_alpha: Any = 1.6
    radial: str = "bagnold"

    def __post_init__(self):
        check_choice("radial", self.radial, RADIAL)


def radial_distribution(alpha: ArrayLike, material: Material) -> jax.Array:
    """Radial distribution `g0`: Bagnold (Eq. 27's factor) or Carnahan–Starling.

    Bagnold `1/(1 - (alpha/alpha_max)^(1/3))` by :func:`jaxbc.bagnold_g0`, or
    Carnahan–Starling `(1 - alpha/2)/(1 - alpha)^3`, as `material.radial` says.

    Parameters
    ----------
    alpha : array_like
        Solids volume fraction, `0 <= alpha < alpha_max` (Bagnold) or `0 <= alpha < 1`
        (Carnahan–Starling).
    material : Material
        Supplies `radial` and, for Bagnold, `alpha_max` (`0 < alpha_max <= 1`).

    Returns
    -------
    jax.Array
        `g0 >= 1` (dimensionless), the broadcast shape of `alpha` (and, for Bagnold,
        `alpha_max`), in their floating dtype.

    Raises
    ------
    ValueError
        Bagnold only (:func:`jaxbc.bagnold_g0`'s checks): concrete non-numeric `alpha` or
        `alpha_max`, `alpha < 0`, `alpha >= alpha_max` or `alpha_max` outside
        `(0, 1]`; Carnahan–Starling: concrete `alpha` outside `[0, 1)` (its pole at 1).
        Traced out-of-range entries give NaN instead.
    TypeError
        Never for `alpha` (checked for both): a non-numeric, complex or `None` `alpha` raises
        `ValueError` naming it.

    Notes
    -----
    Bagnold's `g0` has `d g0/d alpha = +inf` at `alpha = 0` (:func:`jaxbc.bagnold_g0`).
    """
    check_arrays(alpha=alpha)
    if material.radial == "bagnold":
        return bagnold_g0(alpha, material.alpha_max)
    # the pole at alpha = 1 (and g0 < 0 beyond it, alpha < 0 unphysical): refused, as
    # Bagnold's g0 refuses alpha >= alpha_max
    alpha = check_range("alpha", alpha, 0.0, 1.0, hi_open=True, hint=_CS_HINT)
    (alpha,) = as_float(alpha)
    return _carnahan_starling(alpha)


_CS_HINT = "(Carnahan-Starling g0 = (1 - alpha/2)/(1 - alpha)^3 has its pole at alpha = 1)"


def _carnahan_starling(alpha):
    """Carnahan–Starling `g0`, unchecked (for the solvers, whose `alpha < alpha_max`)."""
    return (1.0 - 0.5 * alpha) / (1.0 - alpha) ** 3


def _g0_terms(alpha, theta, material):
    """`(alpha, theta, alpha g0, 1/g0)`, checked, for the closures.

    The closures are written in `alpha g0` and `1/g0`, never `alpha * g0`: with Bagnold's
    `g0`, `d g0/d alpha` is infinite at `alpha = 0` and autodiff of the product gives
    `0 * inf = NaN` where the true derivative of `alpha g0` is 1 (:func:`jaxbc.bagnold_g0`).
    """
    check_arrays(alpha=alpha, theta=theta)
    # every closure refuses a negative Theta (P would be negative, mu_s, kappa, gamma NaN)
    theta = check_range("theta", theta, 0.0)
    if material.radial == "bagnold":
        alpha_max = material.alpha_max
        alpha_g0 = jnp.asarray(alpha_max) * bagnold_contact(alpha, alpha_max)
        inv_g0 = 1.0 / bagnold_g0(alpha, alpha_max)
    else:
        g0 = radial_distribution(alpha, material)
        alpha_g0 = jnp.asarray(alpha, g0.dtype) * g0
        inv_g0 = 1.0 / g0
    alpha, theta = as_float(alpha, theta)
    return alpha, theta, alpha_g0, inv_g0


def contact_factor(alpha, material: Material) -> jax.Array:
    """`alpha g0 / alpha_max`, the contact factor of the wall terms (Eq. 27–30), for the solvers.

    Written in `alpha g0` (Bagnold: :func:`jaxbc.boundary.bagnold_contact`), so that its
    derivative at `alpha = 0` is finite (`1/alpha_max`); `alpha * g0(alpha)` gives NaN there.
    """
    alpha, _, alpha_g0, _ = _g0_terms(alpha, 0.0, material)
    return alpha_g0 / jnp.asarray(material.alpha_max, alpha_g0.dtype)


def solids_pressure(alpha: ArrayLike, theta: ArrayLike, material: Material) -> jax.Array:
    """Solids pressure `P = rho_p alpha Theta (1 + 4 eta alpha g0)` (Lun et al. 1984).

    `eta = (1 + e)/2`; kinetic plus collisional parts, MFiX's `LUN_1984` form.

    Parameters
    ----------
    alpha : array_like
        Solids volume fraction, `0 <= alpha < alpha_max` (Bagnold) or `0 <= alpha < 1`
        (Carnahan–Starling); see :func:`radial_distribution`.
    theta : array_like
        Granular temperature `Theta >= 0`, m^2/s^2 (checked, as in every closure).
    material : Material
        Particle properties (`e`, `d_p`, `rho_p`; `radial` and `alpha_max` for
        `g0`); not checked here.

    Returns
    -------
    jax.Array
        `P >= 0` in Pa, in the broadcast shape of `alpha`, `theta` and the material's
        array fields and their floating dtype.

    Raises
    ------
    ValueError
        For a concrete `theta < 0`, and as for :func:`radial_distribution` (Bagnold:
        concrete `alpha` outside `[0, alpha_max)` or `alpha_max` outside `(0, 1]`;
        Carnahan–Starling: `alpha` outside `[0, 1)`); traced out-of-range entries give NaN
        (eagerly and under `jit` alike, every closure the same); a non-numeric, complex or
        `None` `alpha` or `theta`, or shapes of them that do not broadcast.
    TypeError
        For a non-numeric `material` field.

    Notes
    -----
    `dP/dalpha = rho_p Theta` at `alpha = 0`, finite with either `g0` (written in `alpha g0`).
    """
    return _pressure(*_g0_terms(alpha, theta, material), material)


def shear_viscosity(alpha: ArrayLike, theta: ArrayLike, material: Material) -> jax.Array:
    """Shear viscosity `mu_s` of Lun et al. (1984) with MFiX's `(2 + a)/3` factor.

    `mu_s = ((2 + a)/3) [mu*/(eta (2 - eta) g0) (1 + 8/5 eta alpha g0)
    (1 + 8/5 eta (3 eta - 2) alpha g0) + 3/5 eta mu_b]` with `mu* = (5/96) rho_p d_p
    sqrt(pi Theta)` and the bulk viscosity `mu_b = (256/(5 pi)) mu* alpha^2 g0` (module
    docstring); `a = material.lun_alpha`.

    Parameters
    ----------
    alpha : array_like
        Solids volume fraction, `0 <= alpha < alpha_max` (Bagnold) or `0 <= alpha < 1`
        (Carnahan–Starling); see :func:`radial_distribution`.
    theta : array_like
        Granular temperature `Theta >= 0`, m^2/s^2 (checked, as in every closure).
    material : Material
        Particle properties (`e`, `d_p`, `rho_p`, `lun_alpha`; `radial` and
        `alpha_max` for `g0`); not checked here.

    Returns
    -------
    jax.Array
        `mu_s >= 0` in Pa s (for `0 <= e <= 1`), in the broadcast shape of `alpha`,
        `theta` and the material's array fields and their floating dtype.

    Raises
    ------
    ValueError
        For a concrete `theta < 0`, and as for :func:`radial_distribution` (Bagnold:
        concrete `alpha` outside `[0, alpha_max)` or `alpha_max` outside `(0, 1]`;
        Carnahan–Starling: `alpha` outside `[0, 1)`); traced out-of-range entries give NaN
        (eagerly and under `jit` alike, every closure the same); a non-numeric, complex or
        `None` `alpha` or `theta`, or shapes of them that do not broadcast.
    TypeError
        For a non-numeric `material` field.

    Notes
    -----
    With Bagnold's `g0`, `d mu_s/d alpha = -inf` at `alpha = 0` (the true derivative, a genuine
    singularity, not a rounding artefact: `mu_s` carries `1/g0 = 1 - (alpha/alpha_max)^(1/3)`,
    so for `Theta > 0`, `d mu_s/d alpha = -((2 + a)/3) mu* / (3 eta (2 - eta) alpha_max^(1/3)
    alpha^(2/3)) + O(1)` as `alpha -> 0+`); finite for `alpha > 0` and for
    Carnahan–Starling. `d mu_s/d Theta = +inf` at `Theta = 0` (`mu_s ~ sqrt(Theta)`).
    """
    return _viscosity(*_g0_terms(alpha, theta, material), material)


def conductivity(alpha: ArrayLike, theta: ArrayLike, material: Material) -> jax.Array:
    """Conductivity of granular temperature `kappa` (Lun et al. 1984, MFiX form).

    `kappa = kappa* [(1/g0 + 12/5 eta alpha)(1 + 12/5 eta^2 (4 eta - 3) alpha g0)
    + 64/(25 pi) (41 - 33 eta) (eta alpha)^2 g0]`, `kappa* = 75 rho_p d_p sqrt(pi Theta)
    / (48 eta (41 - 33 eta))` (module docstring).

    Parameters
    ----------
    alpha : array_like
        Solids volume fraction, `0 <= alpha < alpha_max` (Bagnold) or `0 <= alpha < 1`
        (Carnahan–Starling); see :func:`radial_distribution`.
    theta : array_like
        Granular temperature `Theta >= 0`, m^2/s^2 (checked, as in every closure).
    material : Material
        Particle properties (`e`, `d_p`, `rho_p`; `radial` and `alpha_max` for
        `g0`); not checked here.

    Returns
    -------
    jax.Array
        `kappa >= 0` in kg/(m s) (for `0 <= e <= 1`), in the broadcast shape of `alpha`,
        `theta` and the material's array fields and their floating dtype.

    Raises
    ------
    ValueError
        For a concrete `theta < 0`, and as for :func:`radial_distribution` (Bagnold:
        concrete `alpha` outside `[0, alpha_max)` or `alpha_max` outside `(0, 1]`;
        Carnahan–Starling: `alpha` outside `[0, 1)`); traced out-of-range entries give NaN
        (eagerly and under `jit` alike, every closure the same); a non-numeric, complex or
        `None` `alpha` or `theta`, or shapes of them that do not broadcast.
    TypeError
        For a non-numeric `material` field.

    Notes
    -----
    With Bagnold's `g0`, `d kappa/d alpha = -inf` at `alpha = 0` (the true derivative: `kappa`
    carries `1/g0`, `d kappa/d alpha = -kappa* / (3 alpha_max^(1/3) alpha^(2/3)) + O(1)`);
    finite for `alpha > 0` and for Carnahan–Starling. `d kappa/d Theta = +inf` at
    `Theta = 0` (`kappa ~ sqrt(Theta)`).
    """
    return _conductivity(*_g0_terms(alpha, theta, material), material)


def dissipation_rate(alpha: ArrayLike, theta: ArrayLike, material: Material) -> jax.Array:
    """Collisional dissipation `gamma = 12 (1-e^2) rho_p alpha^2 g0 Theta^1.5/(sqrt(pi) d_p)`.

    The rate of fluctuation-energy loss by inelastic particle collisions (Lun et al. 1984);
    zero for elastic particles (`e = 1`).

    Parameters
    ----------
    alpha : array_like
        Solids volume fraction, `0 <= alpha < alpha_max` (Bagnold) or `0 <= alpha < 1`
        (Carnahan–Starling); see :func:`radial_distribution`.
    theta : array_like
        Granular temperature `Theta >= 0`, m^2/s^2 (checked, as in every closure).
    material : Material
        Particle properties (`e`, `d_p`, `rho_p`; `radial` and `alpha_max` for
        `g0`); not checked here.

    Returns
    -------
    jax.Array
        `gamma >= 0` in W/m^3, in the broadcast shape of `alpha`, `theta` and the material's
        array fields and their floating dtype.

    Raises
    ------
    ValueError
        For a concrete `theta < 0`, and as for :func:`radial_distribution` (Bagnold:
        concrete `alpha` outside `[0, alpha_max)` or `alpha_max` outside `(0, 1]`;
        Carnahan–Starling: `alpha` outside `[0, 1)`); traced out-of-range entries give NaN
        (eagerly and under `jit` alike, every closure the same); a non-numeric, complex or
        `None` `alpha` or `theta`, or shapes of them that do not broadcast.
    TypeError
        For a non-numeric `material` field.

    Notes
    -----
    `d gamma/d alpha = 0` and `d gamma/d Theta = 0` at 0 (`gamma ~ alpha (alpha g0) Theta^1.5`).
    """
    return _dissipation(*_g0_terms(alpha, theta, material), material)


# The closures' formulas in `(alpha, theta, alpha g0, 1/g0)`: shared by the checked public
# functions and by :func:`lun_closures` (one g0 for all four).


def _pressure(alpha, theta, ag, inv_g0, material):
    eta = 0.5 * (1.0 + material.e)
    return material.rho_p * alpha * theta * (1.0 + 4.0 * eta * ag)


def _viscosity(alpha, theta, ag, inv_g0, material):
    eta = 0.5 * (1.0 + material.e)
    mu_star = (5.0 / 96.0) * material.rho_p * material.d_p * jnp.sqrt(math.pi * theta)
    mu_b = 256.0 / (5.0 * math.pi) * mu_star * alpha * ag
    kinetic = (
        mu_star
        * inv_g0
        / (eta * (2.0 - eta))
        * (1.0 + 1.6 * eta * ag)
        * (1.0 + 1.6 * eta * (3.0 * eta - 2.0) * ag)
    )
    return (2.0 + material.lun_alpha) / 3.0 * (kinetic + 0.6 * eta * mu_b)


def _conductivity(alpha, theta, ag, inv_g0, material):
    eta = 0.5 * (1.0 + material.e)
    k_star = (
        75.0
        * material.rho_p
        * material.d_p
        * jnp.sqrt(math.pi * theta)
        / (48.0 * eta * (41.0 - 33.0 * eta))
    )
    bracket = (inv_g0 + 2.4 * eta * alpha) * (
        1.0 + 2.4 * eta**2 * (4.0 * eta - 3.0) * ag
    ) + 64.0 / (25.0 * math.pi) * (41.0 - 33.0 * eta) * eta**2 * alpha * ag
    return k_star * bracket


def _dissipation(alpha, theta, ag, inv_g0, material):
    return (
        12.0
        * (1.0 - material.e**2)
        * material.rho_p
        * alpha
        * ag
        * theta**1.5
        / (_SQRT_PI * material.d_p)
    )


class LunClosures(NamedTuple):
    """`P`, `mu_s`, `kappa`, `gamma` at the same `(alpha, Theta)`, and the wall terms'
    contact factor `alpha g0 / alpha_max` there (:func:`lun_closures`)."""

    pressure: jax.Array
    viscosity: jax.Array
    conductivity: jax.Array
    dissipation: jax.Array
    contact: jax.Array


def lun_closures(alpha, theta, material: Material) -> LunClosures:
    """The four closures from one evaluation of `g0`, for the solvers' residuals.

    :func:`solids_pressure`, :func:`shear_viscosity`, :func:`conductivity` and
    :func:`dissipation_rate` share `alpha g0` and `1/g0` (with Bagnold's `g0`, one cube root
    and one `custom_jvp`: :func:`jaxbc._src.boundary.bagnold_terms`), so a residual that
    needs them all traces `g0` once. Nothing is checked: the solvers validated the material
    and keep `alpha` in `[0, alpha_max)` through their unknowns (an `alpha` at or above
    `alpha_max` gives NaN, as the checked closures under `jit`).
    """
    alpha, theta = as_float(alpha, theta)
    if material.radial == "bagnold":
        alpha_max = jnp.asarray(material.alpha_max, alpha.dtype)
        contact, inv_g0 = bagnold_terms(nan_where(~(alpha < alpha_max), alpha), alpha_max)
        ag = alpha_max * contact
    else:
        g0 = _carnahan_starling(alpha)  # unchecked, as Bagnold's here: no cube root to share
        ag, inv_g0 = alpha * g0, 1.0 / g0
        contact = ag / jnp.asarray(material.alpha_max, ag.dtype)
    terms = (alpha, theta, ag, inv_g0, material)
    return LunClosures(_pressure(*terms), _viscosity(*terms), _conductivity(*terms),
                       _dissipation(*terms), contact)  # fmt: skip
