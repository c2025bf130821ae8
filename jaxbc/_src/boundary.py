r"""Johnson–Jackson wall conditions (Eq. 27–31) and Jenkins' limits (Eq. 47–48).

All quantities are per unit wall area, scalar components along the wall (slip direction ``t``).
The contact factor ``alpha / (alpha_max [1 - (alpha/alpha_max)^(1/3)])`` of Eq. 27–30 is written
``alpha g0 / alpha_max`` with Bagnold's radial distribution ``g0 = 1/(1 - (alpha/alpha_max)^(1/3))``
(:func:`bagnold_g0`); pass ``g0=`` to use the solver's own.

Signs: ``S`` (:func:`collisional_wall_stress`) is the tangential force per unit area the
particles exert on the wall, along ``u_slip``; the wall exerts ``-S`` on the particles. The slip
work ``u_slip S >= 0`` feeds fluctuation energy into the flow at the wall and the dissipation
``D >= 0`` (Eq. 29) removes it, so the net flux of fluctuation energy from the wall into the
flow is ``u_slip S - D`` (:func:`granular_energy_flux`).

Where ``phi`` is not given it is computed with :func:`jaxbc.specularity_times_slip` from
``mu`` and ``e_w`` (and the spin correction if ``d_p`` and ``dudn`` are given); the finite
product ``phi u_slip`` is used, so ``u_slip = 0`` with spin is regular.
"""

from __future__ import annotations

import math

import jax.numpy as jnp

from jaxbc._src.domain import as_float, check_range
from jaxbc._src.methods.specularity import specularity_times_slip

__all__ = [
    "bagnold_g0",
    "collisional_wall_stress",
    "granular_energy_flux",
    "energy_flux_residual",
    "jenkins_no_sliding_ratio",
    "jenkins_sliding_ratio",
    "normalised_stress_ratio",
    "slip_residual",
    "stress_ratio",
    "wall_dissipation",
]

_SQRT3 = math.sqrt(3.0)


def bagnold_g0(alpha, alpha_max):
    """Bagnold's radial distribution ``1 / (1 - (alpha/alpha_max)^(1/3))`` (Eq. 27's factor)."""
    alpha = check_range("alpha", alpha, 0.0)
    alpha_max = check_range("alpha_max", alpha_max, 0.0, 1.0, lo_open=True)
    alpha, alpha_max = as_float(alpha, alpha_max)
    return 1.0 / (1.0 - jnp.cbrt(alpha / alpha_max))


def _contact(alpha, alpha_max, g0):
    """``alpha g0 / alpha_max``."""
    if g0 is None:
        g0 = bagnold_g0(alpha, alpha_max)
    alpha, alpha_max, g0 = as_float(alpha, alpha_max, g0)
    return alpha * g0 / alpha_max


def collisional_wall_stress(
    u_slip,
    theta,
    alpha,
    *,
    rho_p,
    alpha_max,
    phi=None,
    mu=None,
    e_w=None,
    d_p=None,
    dudn=None,
    g0=None,
    law="rigid",
    method="auto",
):
    r"""Collisional wall stress ``S_c^b`` (Eq. 30, the second term of Eq. 27).

    ``S = (pi sqrt3 / 6) rho_p (alpha g0 / alpha_max) sqrt(Theta) phi u_slip``.

    Parameters
    ----------
    u_slip : array_like
        Slip velocity (signed component along the wall), m/s.
    theta : array_like
        Granular temperature at the wall, ``>= 0``.
    alpha : array_like
        Solids volume fraction at the wall, ``0 <= alpha < alpha_max``.
    rho_p : array_like
        Particle density.
    alpha_max : array_like
        Packing limit, ``0 < alpha_max <= 1``.
    phi : array_like, optional
        Specularity coefficient (constant, as MFiX and OpenFOAM take it by default). If omitted,
        computed from ``mu``, ``e_w`` (and ``d_p``, ``dudn`` for spin) by ``law``/``method``.
    g0 : array_like, optional
        Radial distribution function; default Bagnold's.
    """
    theta = check_range("theta", theta, 0.0)
    if phi is None:
        if mu is None or e_w is None:
            raise ValueError("give either phi, or mu and e_w to compute it.")
        phi_u = specularity_times_slip(
            u_slip, theta, mu=mu, e_w=e_w, d_p=d_p, dudn=dudn, law=law, method=method
        )
    else:
        phi_u = jnp.asarray(phi) * jnp.asarray(u_slip)
    contact = _contact(alpha, alpha_max, g0)
    theta, rho_p, phi_u = as_float(theta, rho_p, phi_u)
    return (math.pi * _SQRT3 / 6.0) * rho_p * contact * jnp.sqrt(theta) * phi_u


def slip_residual(
    traction,
    u_slip,
    theta,
    alpha,
    *,
    frictional_normal_stress=0.0,
    tan_delta=0.0,
    **stress_kwargs,
):
    r"""Residual of the partial-slip condition, Eq. 27 (Eq. 31 with the defaults).

    ``traction + S + N_f tan(delta) sign(u_slip)``, where ``traction`` is the tangential
    component ``t . (sigma_c + sigma_f) . n`` of the particle stress on the wall, with ``t``
    along the slip direction convention of ``u_slip``. Eq. 27 divided by ``u_sl/|u_sl|``: this
    form has no ``0/0`` at ``u_slip = 0``. A solver drives it to zero. ``stress_kwargs`` go to
    :func:`collisional_wall_stress`.
    """
    s = collisional_wall_stress(u_slip, theta, alpha, **stress_kwargs)
    friction = jnp.asarray(frictional_normal_stress) * jnp.asarray(tan_delta) * jnp.sign(u_slip)
    return jnp.asarray(traction, s.dtype) + s + friction


def wall_dissipation(theta, alpha, *, rho_p, alpha_max, e_w, g0=None):
    r"""Rate of fluctuation-energy dissipation by wall collisions ``D`` (Eq. 29).

    ``D = (pi sqrt3 / 4) rho_p (alpha g0 / alpha_max) (1 - e_w^2) Theta^(3/2)``; Eq. 29's
    ``d_p`` factors cancel.
    """
    theta = check_range("theta", theta, 0.0)
    e_w = check_range("e_w", e_w, 0.0, 1.0)
    contact = _contact(alpha, alpha_max, g0)
    theta, rho_p, e_w = as_float(theta, rho_p, e_w)
    return (math.pi * _SQRT3 / 4.0) * rho_p * contact * (1.0 - e_w * e_w) * theta**1.5


def granular_energy_flux(u_slip, theta, alpha, *, rho_p, alpha_max, e_w, g0=None, **stress_kwargs):
    r"""Net flux of fluctuation energy from the wall into the flow, ``u_slip S - D`` (Eq. 28).

    ``stress_kwargs`` (``phi`` or ``mu`` with optional ``d_p``, ``dudn``, ``law``, ``method``)
    go to :func:`collisional_wall_stress`; ``e_w`` serves both terms.
    """
    if "phi" not in stress_kwargs:
        stress_kwargs.setdefault("e_w", e_w)
    s = collisional_wall_stress(
        u_slip, theta, alpha, rho_p=rho_p, alpha_max=alpha_max, g0=g0, **stress_kwargs
    )
    d = wall_dissipation(theta, alpha, rho_p=rho_p, alpha_max=alpha_max, e_w=e_w, g0=g0)
    return jnp.asarray(u_slip, s.dtype) * s - d


def energy_flux_residual(conductive_flux_into_flow, u_slip, theta, alpha, **kwargs):
    r"""Residual of the granular-energy condition Eq. 28.

    ``q_in - (u_slip S - D)``, with ``q_in = -n . q`` the conductive flux of fluctuation energy
    from the wall into the flow (``n`` the outward normal of the flow domain, ``q`` its
    conductive flux). ``kwargs`` as for :func:`granular_energy_flux`.
    """
    net = granular_energy_flux(u_slip, theta, alpha, **kwargs)
    return jnp.asarray(conductive_flux_into_flow, net.dtype) - net


def jenkins_sliding_ratio(mu):
    """All-sliding limit of the wall stress ratio, ``S/N = mu`` (Eq. 47)."""
    return jnp.asarray(check_range("mu", mu, 0.0))


def jenkins_no_sliding_ratio(r, e_n, beta0=0.0):
    """No-sliding limit ``S/N = (3/7) (1 + beta_0)/(1 + e_n) r`` (Eq. 48)."""
    e_n = check_range("e_n", e_n, 0.0, 1.0)
    beta0 = check_range("beta0", beta0, 0.0, 1.0)
    return (3.0 / 7.0) * (1.0 + beta0) / (1.0 + e_n) * jnp.abs(jnp.asarray(r))


def stress_ratio(r, phi_prime, e_n):
    r"""Wall stress ratio of this model, ``S/N = sqrt(6 pi) r phi' / (1 + e_n)`` (docs/model.md).

    The normal impulse is averaged over the same half range, ``m (1+e_n) sqrt(Theta/(2 pi))``.
    """
    e_n = check_range("e_n", e_n, 0.0, 1.0)
    return math.sqrt(6.0 * math.pi) * jnp.abs(jnp.asarray(r)) * phi_prime / (1.0 + e_n)


def normalised_stress_ratio(r, phi_prime, e_n, beta0=0.0):
    r"""``R = (7/2) (1 + e_n)/(1 + beta_0) S/N`` (Fig. 9); tends to ``k`` as ``r -> inf``."""
    beta0 = check_range("beta0", beta0, 0.0, 1.0)
    return 3.5 * (1.0 + e_n) / (1.0 + beta0) * stress_ratio(r, phi_prime, e_n)
