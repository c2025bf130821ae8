r"""Johnson–Jackson wall conditions (Eq. 27–31) and Jenkins' limits (Eq. 47–48).

All quantities are per unit wall area, scalar components along the wall (slip direction `t`).
The contact factor `alpha / (alpha_max [1 - (alpha/alpha_max)^(1/3)])` of Eq. 27–30 is written
`alpha g0 / alpha_max` with Bagnold's radial distribution `g0 = 1/(1 - (alpha/alpha_max)^(1/3))`
(:func:`bagnold_g0`); pass `g0=` to use the solver's own.

Signs: `S` (:func:`collisional_wall_stress`) is the tangential force per unit area the
particles exert on the wall, along `u_slip`; the wall exerts `-S` on the particles. The slip
work `u_slip S >= 0` feeds fluctuation energy into the flow at the wall and the dissipation
`D >= 0` (Eq. 29) removes it, so the net flux of fluctuation energy from the wall into the
flow is `u_slip S - D` (:func:`granular_energy_flux`).

Where `phi` is not given it is computed with :func:`jaxbc.specularity_times_slip` from
`mu` and `e_w` (and the spin correction if `d_p` and `dudn` are given); the finite
product `phi u_slip` is used, so `u_slip = 0` with spin is regular.

Every wall term takes the wall cell's state `(u_slip, theta, alpha)` as its three positional
arguments, in that order (:func:`wall_dissipation` too, though `D` does not depend on the
slip); everything else, a residual's given traction or flux included, is keyword-only.

Inputs are real numbers or arrays (lists and tuples as NumPy takes them) that broadcast
together; complex, `None` and non-numeric inputs, and shapes that do not broadcast, raise
`ValueError` naming the parameter. Every wall term is finite with finite derivatives on its
whole domain, `alpha = 0` and `Theta = 0` included (each function's Notes).
"""

from __future__ import annotations

import math

import jax
import jax.numpy as jnp
import numpy as np
from jax.custom_derivatives import SymbolicZero
from jax.typing import ArrayLike

from jaxbc._src.collision import CollisionLaw, resolve_law
from jaxbc._src.domain import (
    UNKNOWN,
    as_float,
    check_broadcast,
    check_number,
    check_range,
    in_float32,
    nan_where,
    value_now,
)
from jaxbc._src.kinematics import Kinematics
from jaxbc._src.methods.base import Method
from jaxbc._src.methods.coefficient import specularity_times_slip
from jaxbc._src.methods.evaluation import agreeing, wall_law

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
_R_SLIDING = 1e12  # |r| beyond which every collision slides: r phi' is its limit to rounding


def stress_kernel(phi_u, theta, contact, rho_p):
    """Eq. 30 unchecked: `(pi sqrt3/6) rho_p contact sqrt(Theta) phi u`, `contact =
    alpha g0 / alpha_max` (for solvers that validated their parameters once)."""
    return (math.pi * _SQRT3 / 6.0) * rho_p * contact * jnp.sqrt(theta) * phi_u


def dissipation_kernel(theta, contact, rho_p, e_w):
    """Eq. 29 unchecked: `(pi sqrt3/4) rho_p contact (1 - e_w^2) Theta^1.5`."""
    return (math.pi * _SQRT3 / 4.0) * rho_p * contact * (1.0 - e_w * e_w) * theta**1.5


def _alpha_fraction(alpha, alpha_max):
    """Checked `alpha` and `alpha_max`: `0 < alpha_max <= 1`, `0 <= alpha < alpha_max`."""
    check_number("alpha", alpha, required=True)
    check_number("alpha_max", alpha_max, required=True)
    check_broadcast(alpha=alpha, alpha_max=alpha_max)
    alpha_max = check_range("alpha_max", alpha_max, 0.0, 1.0, lo_open=True)
    alpha = check_range("alpha", alpha, 0.0)
    a, a_max = value_now(alpha), value_now(alpha_max)
    if a is not UNKNOWN and a_max is not UNKNOWN:
        a, a_max = np.broadcast_arrays(np.asarray(a), np.asarray(a_max))
        at_packing = a >= a_max  # compared directly: the ratio can round to 1 below packing
        if np.any(at_packing):
            first = (a[at_packing] / a_max[at_packing]).ravel()[0].item()
            raise ValueError(
                f"alpha / alpha_max must lie in [0, 1); got {first!r}. The solids fraction at "
                "the wall must stay below the packing limit alpha_max."
            )
    alpha, alpha_max = as_float(alpha, alpha_max)
    return nan_where(~(alpha < alpha_max), alpha), alpha_max


def _cbrt_and_gap(alpha, alpha_max):
    """`x = alpha/alpha_max`, `c = x^(1/3)`, `s = 1 + c + c^2`, and `a`, `m`, `d = m - a`: `alpha`
    and `alpha_max` scaled by the same power of two so that `m` lies in `[0.5, 1)`.

    `1 - c = (1 - x)/s = d/(m s)`: the subtraction `d` is exact near packing (Sterbenz), where
    `1 - cbrt(x)` loses every digit (and, `cbrt` rounding up, turned negative: `g0 = -4.5e15`
    one ulp below packing). The scaling keeps `d` a normal number for any `alpha_max`: unscaled,
    `alpha_max - alpha` is subnormal near packing for `alpha_max < 1e-292` and the CPU flushes it
    to 0 (`g0 = inf`). Callers form `g0 = s m/d` and `alpha g0/alpha_max = s a/d` with one
    division each (XLA rewrites nested divisions `(a/b)/(c/b)` as `(a b)/(b c)`).
    """
    x = alpha / alpha_max
    c = jnp.cbrt(x)
    e = jnp.frexp(alpha_max)[1]
    a, m = jnp.ldexp(alpha, -e), jnp.ldexp(alpha_max, -e)
    return x, c, 1.0 + c + c * c, a, m, m - a


@jax.custom_jvp
def _g0(alpha, alpha_max):
    """Bagnold's `g0`, unchecked; `custom_jvp`: autodiff through `cbrt` gives `inf * 0`."""
    _, _, s, _, m, d = _cbrt_and_gap(alpha, alpha_max)
    return s * (m / d)


def _linear(pairs, like):
    """`sum(coef * t)` over the pairs whose tangent `t` is not a symbolic zero: a constant
    `alpha` (zero tangent) at 0 then adds nothing, not `inf * 0 = NaN` (forward mode)."""
    terms = [c * t for c, t in pairs if not isinstance(t, SymbolicZero)]
    return sum(terms[1:], terms[0]) if terms else jnp.zeros_like(like)


def _g0_slopes(alpha, alpha_max):
    """`g0`, `dg0/dalpha` and `dg0/dalpha_max` (and the cube-root terms)."""
    x, c, s, a, m, d = _cbrt_and_gap(alpha, alpha_max)
    g0 = s * (m / d)
    # dg0/dx = g0^2 / (3 x^(2/3)): +inf at x = 0 (the true one-sided derivative, as JAX gives
    # for sqrt at 0); dg0/dalpha_max = -x dg0/dx / alpha_max = -g0^2 c / (3 alpha_max) is
    # written without x / c^2, so it is 0, not inf * 0, at alpha = 0
    g0_sq_3 = g0 * g0 / 3.0
    return g0, g0_sq_3 / (c * c * alpha_max), -g0_sq_3 * c / alpha_max, (x, c, s, a, d)


@jax.custom_jvp
def _g0_gradient(alpha, alpha_max):
    """`(dg0/dalpha, dg0/dalpha_max)`, differentiable once more in closed form: autodiff of
    `g0^2 / (3 c^2 alpha_max)` meets `inf - inf` at `alpha = 0` (NaN where the true
    `d2 g0/dalpha2` is `-inf`) and `inf * 0` for tiny `alpha`."""
    _, d_da, d_dm, _ = _g0_slopes(alpha, alpha_max)
    return d_da, d_dm


def _g0_gradient_jvp(primals, tangents):
    alpha, alpha_max = primals
    g0, d_da, d_dm, (_, c, _, _, _) = _g0_slopes(alpha, alpha_max)
    # g0 = G(x), x = alpha/alpha_max, c = x^(1/3), G = 1/(1 - c): with G' = g0^2/(3 c^2),
    # G'' = 2 g0^3 (2c - 1)/(9 c^5), G' + x G'' = g0^3 (1 + c)/(9 c^2),
    # 2 x G' + x^2 G'' = 2 g0^3 c (2 - c)/9 (each one product: no inf * 0 at c = 0)
    m2 = alpha_max * alpha_max
    g3 = g0 * g0 * g0
    c2 = c * c
    h_aa = (2.0 / 9.0) * g3 * (2.0 * c - 1.0) / (c2 * c2 * c * m2)  # -inf at alpha = 0
    h_am = -g3 * (1.0 + c) / (9.0 * c2 * m2)  # -inf at alpha = 0
    h_mm = (2.0 / 9.0) * g3 * c * (2.0 - c) / m2
    da, dm = tangents
    return (d_da, d_dm), (
        _linear(zip((h_aa, h_am), (da, dm), strict=True), d_da),
        _linear(zip((h_am, h_mm), (da, dm), strict=True), d_dm),
    )


_g0_gradient.defjvp(_g0_gradient_jvp, symbolic_zeros=True)


def _g0_jvp(primals, tangents):
    alpha, alpha_max = primals
    g0 = _g0(alpha, alpha_max)
    d_da, d_dm = _g0_gradient(alpha, alpha_max)
    return g0, _linear(zip((d_da, d_dm), tangents, strict=True), g0)


_g0.defjvp(_g0_jvp, symbolic_zeros=True)


@jax.custom_jvp
def _contact_bagnold(alpha, alpha_max):
    """`alpha g0 / alpha_max` with Bagnold's `g0`, unchecked; finite derivatives at 0."""
    _, _, s, a, _, d = _cbrt_and_gap(alpha, alpha_max)
    return s * (a / d)


@_contact_bagnold.defjvp
def _contact_bagnold_jvp(primals, tangents):
    alpha, alpha_max = primals
    d_alpha, d_alpha_max = tangents
    x, c, s, a, m, d = _cbrt_and_gap(alpha, alpha_max)
    g0 = s * (m / d)
    # d(x g0)/dx = g0 + x g0' = g0 + g0^2 c / 3: 1 at x = 0 (autodiff gives 0 * inf = NaN)
    slope = (g0 + g0 * g0 * c / 3.0) / alpha_max
    # one product: where the slope overflows (alpha_max near the smallest normal, alpha near
    # packing) a zero tangent of alpha_max gives inf, not inf - inf * 0 = NaN
    return s * (a / d), slope * (d_alpha - x * d_alpha_max)


@jax.custom_jvp
def bagnold_terms(alpha, alpha_max):
    """`(alpha g0 / alpha_max, 1/g0)` with Bagnold's `g0`, unchecked: the two factors the
    solvers' closures and wall terms need, from one cube root (one `custom_jvp`: the
    derivative of `alpha g0` is finite at `alpha = 0`, that of `1/g0` is `-inf`, its true
    value). For inputs the solver keeps in `0 <= alpha < alpha_max`."""
    _, _, s, a, m, d = _cbrt_and_gap(alpha, alpha_max)
    return s * (a / d), 1.0 / (s * (m / d))


def _bagnold_terms_jvp(primals, tangents):
    alpha, alpha_max = primals
    g0, dg_da, dg_dm, (x, c, s, a, d) = _g0_slopes(alpha, alpha_max)
    slope = (g0 + g0 * g0 * c / 3.0) / alpha_max  # one product, as _contact_bagnold_jvp
    d_contact = slope * _linear(zip((1.0, -x), tangents, strict=True), x)
    inv = 1.0 / g0
    d_inv = -(inv * inv) * _linear(zip((dg_da, dg_dm), tangents, strict=True), x)  # -dg0/g0^2
    return (s * (a / d), inv), (d_contact, d_inv)


bagnold_terms.defjvp(_bagnold_terms_jvp, symbolic_zeros=True)


@in_float32
def bagnold_g0(alpha: ArrayLike, alpha_max: ArrayLike) -> jax.Array:
    """Bagnold's radial distribution `1 / (1 - (alpha/alpha_max)^(1/3))` (Eq. 27's factor).

    Parameters
    ----------
    alpha : array_like
        Solids volume fraction, `0 <= alpha < alpha_max`.
    alpha_max : array_like
        Packing limit, `0 < alpha_max <= 1`. `alpha` and `alpha_max` broadcast.

    Returns
    -------
    jax.Array
        `g0 >= 1`, finite for every `alpha` in `[0, alpha_max)`: `1` at `alpha = 0`, about
        `3 / (1 - alpha/alpha_max)` just below packing (`1.76e16` one ulp below `0.65`).

    Raises
    ------
    ValueError
        For concrete values out of range, `alpha = alpha_max` included (`g0` is infinite
        there: a packed wall cell is an input error, not a value), non-numeric, complex or
        `None` input, or shapes that do not broadcast. Under `jit`: NaN for out-of-range
        entries.

    Notes
    -----
    `1 - (alpha/alpha_max)^(1/3)` is formed as `(1 - x)/(1 + x^(1/3) + x^(2/3))` with
    `1 - x = (alpha_max - alpha)/alpha_max`, so it keeps its relative accuracy up to packing.
    The derivative `d g0/d alpha = g0^2 / (3 alpha_max x^(2/3))` is `+inf` at `alpha = 0` (the
    true one-sided derivative); `d g0/d alpha_max` is 0 there. Wall terms and closures carry
    `alpha g0`, whose derivative is finite at 0 (use them, not `alpha * bagnold_g0(...)`).
    """
    alpha, alpha_max = _alpha_fraction(alpha, alpha_max)
    return _g0(alpha, alpha_max)


def bagnold_contact(alpha, alpha_max):
    """Checked `alpha g0 / alpha_max` with Bagnold's `g0` (Eq. 27's contact factor), with the
    finite derivative `1/alpha_max` at `alpha = 0` (for the wall terms and the closures)."""
    alpha, alpha_max = _alpha_fraction(alpha, alpha_max)
    return _contact_bagnold(alpha, alpha_max)


def _contact(alpha, alpha_max, g0):
    """`alpha g0 / alpha_max`, checked."""
    if g0 is None:
        return bagnold_contact(alpha, alpha_max)
    g0 = check_range("g0", g0, 0.0, lo_open=True)
    check_broadcast(alpha=alpha, alpha_max=alpha_max, g0=g0)
    alpha, alpha_max = _alpha_fraction(alpha, alpha_max)
    alpha, alpha_max, g0 = as_float(alpha, alpha_max, g0)
    return alpha * g0 / alpha_max


@in_float32
def collisional_wall_stress(
    u_slip: ArrayLike,
    theta: ArrayLike,
    alpha: ArrayLike,
    *,
    rho_p: ArrayLike,
    alpha_max: ArrayLike,
    phi: ArrayLike | None = None,
    mu: ArrayLike | None = None,
    e_w: ArrayLike | None = None,
    d_p: ArrayLike | None = None,
    dudn: ArrayLike | None = None,
    g0: ArrayLike | None = None,
    law: str | CollisionLaw | None = None,
    method: str | Method = "auto",
    kinematics: Kinematics | None = None,
) -> jax.Array:
    r"""Collisional wall stress `S_c^b` (Eq. 30, the second term of Eq. 27).

    `S = (pi sqrt3 / 6) rho_p (alpha g0 / alpha_max) sqrt(Theta) phi u_slip`.

    Parameters
    ----------
    u_slip : array_like
        Slip velocity (signed component along the wall), m/s.
    theta : array_like
        Granular temperature at the wall, `>= 0`.
    alpha : array_like
        Solids volume fraction at the wall, `0 <= alpha < alpha_max`.
    rho_p : array_like
        Particle density, `> 0`.
    alpha_max : array_like
        Packing limit, `0 < alpha_max <= 1`.
    phi : array_like, optional
        Constant specularity coefficient, `0 <= phi <= 1` (as MFiX and OpenFOAM take it by
        default). If omitted, computed by :func:`jaxbc.specularity_times_slip` from `mu`,
        `e_w` (or a law instance) and `d_p`, `dudn` for spin, with `law` and
        `method`.
    mu, e_w, d_p, dudn, law, method, kinematics
        As for :func:`jaxbc.specularity`; they conflict with `phi`.
    g0 : array_like, optional
        Radial distribution function `> 0`; default Bagnold's (:func:`bagnold_g0`).

    Returns
    -------
    jax.Array
        `S` (Pa), along `u_slip` (along the contact slip `u` with spin): the force per unit
        area the particles exert on the wall; finite on the whole domain.

    Raises
    ------
    ValueError
        For concrete values out of range (`alpha >= alpha_max` included); non-numeric,
        complex or `None` input; shapes that do not broadcast (naming both); `phi` given
        together with any of `mu`, `e_w`, `d_p`, `dudn`, a law instance or a method;
        neither `phi` nor a way to compute it. Under `jit`: NaN for out-of-range entries;
        NaN input gives NaN.

    Notes
    -----
    Values at the edges (limits derived from Eq. 29–30 and 47):

    * `alpha = 0` (a dilute cell): `S = 0`, `dS/dalpha = S|_(contact = 1) / alpha_max`
      (finite), `dS/dalpha_max = 0`. Just below packing `S` is large and positive along the
      slip (`g0 ~ 3/(1 - alpha/alpha_max)`).
    * `Theta = 0` (a cold cell) with `phi` computed: `S = 0` and, every collision sliding,
      `dS/dTheta = (pi sqrt3/6) rho_p (alpha g0/alpha_max) mu (1 + e_w) g(inf) sign(u) /
      sqrt(2 pi)`, `u` the contact slip (Eq. 46; `g(inf) = 1` for the rigid and Wu et al.
      laws); `dS/du_slip = dS/dmu = 0`. With a constant `phi`, `S ~ sqrt(Theta)` and
      `dS/dTheta` is infinite at `Theta = 0` (the true derivative: `+-inf`, NaN for
      `u_slip = 0`).
    * `u_slip = +-inf` (or a contact slip `|u| > 1e12 sqrt(3 Theta)`, where `r phi'` is its
      limit to rounding) with `phi` computed: the all-sliding value, `Theta` times the slope
      above: finite, with `dS/du_slip = 0` and the exact `dS/dTheta`.
    * `u_slip = 0` with spin: finite (the product `phi u_slip`, Eq. 46), with finite
      derivatives; without spin `S = 0`.
    * `mu = 0`: `S = 0` (`phi' = 0`); `e_w = 0` and `1`: finite.
    """
    check_number("u_slip", u_slip, required=True)
    theta = check_range("theta", theta, 0.0, required=True)
    rho_p = check_range("rho_p", rho_p, 0.0, lo_open=True, required=True)
    check_broadcast(
        u_slip=u_slip,
        theta=theta,
        alpha=alpha,
        rho_p=rho_p,
        alpha_max=alpha_max,
        phi=phi,
        mu=mu,
        e_w=e_w,
        d_p=d_p,
        dudn=dudn,
        g0=g0,
    )
    if phi is None:
        law = wall_law(law, method)  # a wall model's own law, unless given
        if isinstance(law, str) and mu is None and e_w is None:
            raise ValueError(
                "give either phi (a constant specularity coefficient), or mu and e_w (or a law "
                "instance) to compute it."
            )
        # r = +-inf: Theta = 0 (a cold wall cell) or an infinite slip (or |r| > 1e12). Every
        # collision slides and r phi' -> mu (1 + e_w) g(inf)/sqrt(6 pi), so sqrt(Theta) phi u =
        # sqrt(3) Theta r phi' is linear in Theta: S = 0 at Theta = 0 with a finite slope
        # dS/dTheta (autodiff of sqrt(Theta) phi u gives inf * 0), finite for u = +-inf. The
        # limit is written out (double where: the regular branch sees Theta = 1, u = 0 there).
        check_number("d_p", d_p)
        check_number("dudn", dudn)
        theta_f, u_f = as_float(theta, u_slip)
        spin = d_p is not None and dudn is not None
        u_c = (
            u_f - 0.25 * jnp.asarray(d_p, u_f.dtype) * jnp.asarray(dudn, u_f.dtype) if spin else u_f
        )
        # beyond |r| = 1e12 the limit is phi' itself to rounding (at 1e8 already: r phi' /
        # limit - 1 < 3e-16 for exact, quadrature and fit; 1.5e-8 for the surrogate, inside
        # its error, and ~1/r), and it keeps dS/dTheta: through phi'(r), d phi'/dr ~ 1/r^2
        # underflows at r ~ 1e160 (the slope came out halved at u_slip = 1e300)
        cold = (theta_f == 0) | (jnp.abs(u_c) > _R_SLIDING * jnp.sqrt(3.0 * theta_f))
        theta_eval = jnp.where(cold, jnp.ones_like(theta_f), theta_f)
        u_eval = jnp.where(cold, jnp.zeros_like(u_f), u_f)
        dudn_eval = jnp.where(cold, 0.0, jnp.asarray(dudn, u_f.dtype)) if spin else dudn
        cold_slope = _cold_wall_slope(u_c, mu, e_w, law)
        phi_u = specularity_times_slip(
            u_eval,
            theta_eval,
            mu=mu,
            e_w=e_w,
            d_p=d_p,
            dudn=dudn_eval,
            law=law,
            method=method,
            kinematics=kinematics,
        )
    else:
        conflicts = [
            n for n, v in (("mu", mu), ("e_w", e_w), ("d_p", d_p), ("dudn", dudn)) if v is not None
        ]
        if law is not None and not isinstance(law, str):
            conflicts.append("law")
        if not (isinstance(method, str) and method == "auto"):
            conflicts.append("method")
        if kinematics is not None:
            conflicts.append("kinematics")
        if conflicts:
            raise ValueError(
                f"phi is a constant specularity coefficient: {', '.join(conflicts)} would "
                "compute another and conflict with it. Pass phi alone, or leave phi out."
            )
        check_number("u_slip", u_slip)
        phi = check_range("phi", phi, 0.0, 1.0)
        phi_u = jnp.asarray(phi) * jnp.asarray(u_slip)
        cold, theta_eval, cold_slope = False, theta, 0.0
    contact = _contact(alpha, alpha_max, g0)
    theta, theta_eval, rho_p, phi_u, cold_slope = as_float(
        theta, theta_eval, rho_p, phi_u, cold_slope
    )
    regular = stress_kernel(phi_u, theta_eval, contact, rho_p)
    if cold is False:
        return regular
    at_cold = (math.pi * _SQRT3 / 6.0) * rho_p * contact * cold_slope * theta
    return jnp.where(cold, at_cold, regular)


def _cold_wall_slope(u, mu, e_w, law):
    """`sqrt(Theta) phi u_sl / Theta` as `r -> inf`: `mu (1 + e_w) g(inf) sign(u)/sqrt(2 pi)`.

    As `r = u/sqrt(3 Theta) -> inf` (`Theta -> 0` or `|u| -> inf`), `r phi'(r) -> mu (1 + e_w)
    g(inf) / sqrt(6 pi)` (every collision slides; Eq. 47), so `sqrt(Theta) phi' u = sqrt(3)
    Theta r phi'` is linear in `Theta` with this slope; `u` is the contact slip (Eq. 46).
    """
    if not isinstance(law, str):
        mu, e_w = law.mu, law.e_w
    law_obj = resolve_law(law)
    # g at a psi beyond any saturation (1 for the rigid and Wu et al. laws)
    g_inf = law_obj.g(jnp.asarray(1e30, u.dtype))
    mu, e_w = (jnp.asarray(x, u.dtype) for x in (mu, e_w))
    return mu * (1.0 + e_w) * g_inf * jnp.sign(u) / math.sqrt(2.0 * math.pi)


@in_float32
def slip_residual(
    u_slip: ArrayLike,
    theta: ArrayLike,
    alpha: ArrayLike,
    *,
    traction: ArrayLike,
    frictional_normal_stress: ArrayLike = 0.0,
    tan_delta: ArrayLike = 0.0,
    **stress_kwargs,
) -> jax.Array:
    r"""Residual of the partial-slip condition, Eq. 27 (Eq. 31 with the defaults).

    `traction + S + N_f tan(delta) sign(u_slip)`: Eq. 27 divided by `u_sl/|u_sl|`, so
    there is no `0/0` at `u_slip = 0`. A solver drives it to zero.

    Parameters
    ----------
    u_slip, theta, alpha : array_like
        As for :func:`collisional_wall_stress` (the wall cell's state, the positional
        arguments of every wall term).
    traction : array_like
        Tangential component `t . (sigma_c + sigma_f) . n` of the particle stress on the wall
        (Pa), `t` along the slip direction convention of `u_slip`.
    frictional_normal_stress : array_like
        Frictional normal stress `N_f >= 0` (Pa); 0 gives Eq. 31.
    tan_delta : array_like
        Tangent of the wall's angle of internal friction, `>= 0`.
    **stress_kwargs
        Keyword arguments of :func:`collisional_wall_stress` (`rho_p`, `alpha_max`, `phi`
        or `mu`/`e_w`, ...).

    Returns
    -------
    jax.Array
        The residual (Pa).

    Raises
    ------
    ValueError
        As for :func:`collisional_wall_stress`; for negative `frictional_normal_stress` or
        `tan_delta`; for a non-numeric, complex or `None` `traction`.
    """
    check_number("traction", traction, required=True)
    n_f = check_range("frictional_normal_stress", frictional_normal_stress, 0.0, required=True)
    tan_delta = check_range("tan_delta", tan_delta, 0.0, required=True)
    check_broadcast(
        traction=traction,
        u_slip=u_slip,
        theta=theta,
        alpha=alpha,
        frictional_normal_stress=n_f,
        tan_delta=tan_delta,
    )
    s = collisional_wall_stress(u_slip, theta, alpha, **stress_kwargs)
    friction = n_f * tan_delta * jnp.sign(jnp.asarray(u_slip))
    return jnp.asarray(traction, s.dtype) + s + friction


@in_float32
def wall_dissipation(
    u_slip: ArrayLike,
    theta: ArrayLike,
    alpha: ArrayLike,
    *,
    rho_p: ArrayLike,
    alpha_max: ArrayLike,
    e_w: ArrayLike,
    g0: ArrayLike | None = None,
) -> jax.Array:
    r"""Rate of fluctuation-energy dissipation by wall collisions `D` (Eq. 29).

    `D = (pi sqrt3 / 4) rho_p (alpha g0 / alpha_max) (1 - e_w^2) Theta^(3/2)`; Eq. 29's
    `d_p` factors cancel.

    Parameters
    ----------
    u_slip : array_like
        Slip velocity (m/s): the wall cell's state is the first three arguments of every wall
        term. `D` does not depend on it (`dD/du_slip = 0`); it sets the result's shape
        (broadcast) and dtype as in :func:`collisional_wall_stress`, and NaN propagates.
    theta : array_like
        Granular temperature at the wall, `>= 0`.
    alpha : array_like
        Solids volume fraction at the wall, `0 <= alpha < alpha_max`.
    rho_p : array_like
        Particle density, `> 0`.
    alpha_max : array_like
        Packing limit, `0 < alpha_max <= 1`.
    e_w : array_like
        Particle–wall restitution coefficient, `0 <= e_w <= 1`.
    g0 : array_like, optional
        Radial distribution `> 0`; default Bagnold's.

    Returns
    -------
    jax.Array
        `D >= 0` (W/m^2), of the broadcast shape of every argument.

    Raises
    ------
    ValueError
        For concrete values out of range (`alpha >= alpha_max` included); non-numeric,
        complex or `None` input; shapes that do not broadcast (naming both). Under `jit`:
        NaN for out-of-range entries; NaN input gives NaN.

    Notes
    -----
    Finite, with finite derivatives, on the whole domain: `D = 0` at `Theta = 0`, `alpha = 0`
    or `e_w = 1`; `dD/dalpha = D|_(contact = 1) / alpha_max` at `alpha = 0` (the contact
    factor `alpha g0/alpha_max = x + x^(4/3) + ...`, `x = alpha/alpha_max`) and
    `dD/dalpha_max = 0` there; `dD/dTheta = 0` at `Theta = 0`.
    """
    check_number("u_slip", u_slip, required=True)
    theta = check_range("theta", theta, 0.0, required=True)
    e_w = check_range("e_w", e_w, 0.0, 1.0, required=True)
    rho_p = check_range("rho_p", rho_p, 0.0, lo_open=True, required=True)
    shape = check_broadcast(
        u_slip=u_slip, theta=theta, alpha=alpha, rho_p=rho_p, alpha_max=alpha_max, e_w=e_w, g0=g0
    )
    contact = _contact(alpha, alpha_max, g0)
    u, theta, rho_p, e_w = as_float(u_slip, theta, rho_p, e_w)
    d = jnp.broadcast_to(dissipation_kernel(theta, contact, rho_p, e_w), shape)
    return nan_where(jnp.isnan(u), d)  # independent of u_slip, but NaN input stays NaN


@in_float32
def granular_energy_flux(
    u_slip: ArrayLike,
    theta: ArrayLike,
    alpha: ArrayLike,
    *,
    rho_p: ArrayLike,
    alpha_max: ArrayLike,
    e_w: ArrayLike | None = None,
    g0: ArrayLike | None = None,
    **stress_kwargs,
) -> jax.Array:
    r"""Net flux of fluctuation energy from the wall into the flow, `u_slip S - D` (Eq. 28).

    Parameters
    ----------
    u_slip, theta, alpha, rho_p, alpha_max, g0
        As for :func:`collisional_wall_stress`.
    e_w : array_like, optional
        Particle–wall restitution `0 <= e_w <= 1`, for `D` (Eq. 29) and, unless `phi` is
        given, for `phi`. Taken from the law when `law` is a law instance (a wall model's
        own law included): then leave it out or give the law's own value.
    **stress_kwargs
        `phi`, or `mu` with optional `d_p`, `dudn`, `law`, `method`: as for
        :func:`collisional_wall_stress`.

    Returns
    -------
    jax.Array
        `u_slip S - D` (W/m^2); positive when the wall feeds fluctuation energy into the flow.

    Raises
    ------
    ValueError
        As for :func:`collisional_wall_stress` and :func:`wall_dissipation`; `e_w` missing,
        or given together with a law instance whose own `e_w` differs.

    Notes
    -----
    At the edges as :func:`collisional_wall_stress` and :func:`wall_dissipation`: finite
    values and derivatives at `alpha = 0`, `Theta = 0` (`phi` computed: slope
    `u_slip dS/dTheta`), `u_slip = 0` with spin.
    """
    law = wall_law(stress_kwargs.get("law"), stress_kwargs.get("method", "auto"))
    if not isinstance(law, str):
        e_w_d = law.e_w
        if e_w is not None:  # the law's own e_w (to rounding), else an error
            e_w = check_range("e_w", e_w, 0.0, 1.0)
            e_w_d = nan_where(agreeing("e_w", e_w, law.e_w, law, "e_w"), e_w_d)
            if "phi" not in stress_kwargs:
                stress_kwargs["e_w"] = e_w
    else:
        if e_w is None:
            raise ValueError("e_w is required (wall dissipation, Eq. 29).")
        e_w_d = e_w
        if "phi" not in stress_kwargs:
            stress_kwargs["e_w"] = e_w
    s = collisional_wall_stress(
        u_slip, theta, alpha, rho_p=rho_p, alpha_max=alpha_max, g0=g0, **stress_kwargs
    )
    d = wall_dissipation(u_slip, theta, alpha, rho_p=rho_p, alpha_max=alpha_max, e_w=e_w_d, g0=g0)
    return jnp.asarray(u_slip, s.dtype) * s - d


@in_float32
def energy_flux_residual(
    u_slip: ArrayLike,
    theta: ArrayLike,
    alpha: ArrayLike,
    *,
    conductive_flux_into_flow: ArrayLike,
    **kwargs,
) -> jax.Array:
    r"""Residual of the granular-energy condition Eq. 28.

    `q_in - (u_slip S - D)`, with `q_in = -n . q` the conductive flux of fluctuation energy
    from the wall into the flow (`n` the outward normal of the flow domain, `q` its
    conductive flux).

    Parameters
    ----------
    u_slip, theta, alpha : array_like
        As for :func:`granular_energy_flux` (the wall cell's state, the positional
        arguments of every wall term).
    conductive_flux_into_flow : array_like
        `q_in` (W/m^2).
    **kwargs
        As for :func:`granular_energy_flux`.

    Returns
    -------
    jax.Array
        The residual (W/m^2); zero where the condition holds.

    Raises
    ------
    ValueError
        As for :func:`granular_energy_flux`.
    """
    check_number("conductive_flux_into_flow", conductive_flux_into_flow, required=True)
    check_broadcast(
        conductive_flux_into_flow=conductive_flux_into_flow,
        u_slip=u_slip,
        theta=theta,
        alpha=alpha,
    )
    net = granular_energy_flux(u_slip, theta, alpha, **kwargs)
    return jnp.asarray(conductive_flux_into_flow, net.dtype) - net


@in_float32
def jenkins_sliding_ratio(mu: ArrayLike) -> jax.Array:
    """All-sliding limit of the wall stress ratio, `S/N = mu` (Eq. 47).

    Parameters
    ----------
    mu : array_like
        Particle–wall friction coefficient, `>= 0`.

    Returns
    -------
    jax.Array
        `S/N`.

    Raises
    ------
    ValueError
        For concrete `mu < 0`; non-numeric, complex or `None` input. Under `jit`: NaN.
    """
    return jnp.asarray(check_range("mu", mu, 0.0, required=True))


@in_float32
def jenkins_no_sliding_ratio(r: ArrayLike, e_w: ArrayLike, beta0: ArrayLike = 0.0) -> jax.Array:
    """No-sliding limit `S/N = (3/7) (1 + beta_0)/(1 + e_w) r` (Eq. 48).

    Parameters
    ----------
    r : array_like
        Normalised slip `u / sqrt(3 Theta)`.
    e_w : array_like
        Particle–wall normal restitution, `0 <= e_w <= 1`.
    beta0 : array_like
        Tangential restitution of Jenkins' no-sliding collisions, `0 <= beta0 <= 1`.

    Returns
    -------
    jax.Array
        `S/N`, even in `r`.

    Raises
    ------
    ValueError
        For concrete values out of range; non-numeric, complex or `None` input; shapes
        that do not broadcast (naming both). Under `jit`: NaN.
    """
    check_number("r", r, required=True)
    e_w = check_range("e_w", e_w, 0.0, 1.0, required=True)
    beta0 = check_range("beta0", beta0, 0.0, 1.0, required=True)
    check_broadcast(r=r, e_w=e_w, beta0=beta0)
    return (3.0 / 7.0) * (1.0 + beta0) / (1.0 + e_w) * jnp.abs(jnp.asarray(r))


@in_float32
def stress_ratio(r: ArrayLike, phi_prime: ArrayLike, e_w: ArrayLike) -> jax.Array:
    r"""Wall stress ratio of this model, `S/N = sqrt(6 pi) r phi' / (1 + e_w)` (docs/model.md).

    The normal impulse is averaged over the same half range, `m (1+e_w) sqrt(Theta/(2 pi))`.

    Parameters
    ----------
    r : array_like
        Normalised slip.
    phi_prime : array_like
        `phi'(r, k)` at the same points, `>= 0`.
    e_w : array_like
        Particle–wall normal restitution, `0 <= e_w <= 1`.

    Returns
    -------
    jax.Array
        `S/N`, even in `r`.

    Raises
    ------
    ValueError
        For concrete values out of range; non-numeric, complex or `None` input; shapes
        that do not broadcast (naming both). Under `jit`: NaN.
    """
    check_number("r", r, required=True)
    phi_prime = check_range("phi_prime", phi_prime, 0.0, required=True)
    e_w = check_range("e_w", e_w, 0.0, 1.0, required=True)
    check_broadcast(r=r, phi_prime=phi_prime, e_w=e_w)
    return math.sqrt(6.0 * math.pi) * jnp.abs(jnp.asarray(r)) * phi_prime / (1.0 + e_w)


@in_float32
def normalised_stress_ratio(
    r: ArrayLike, phi_prime: ArrayLike, e_w: ArrayLike, beta0: ArrayLike = 0.0
) -> jax.Array:
    r"""`R = (7/2) (1 + e_w)/(1 + beta_0) S/N` (Fig. 9); tends to `k` as `r -> inf`.

    Parameters
    ----------
    r, phi_prime, e_w
        As for :func:`stress_ratio`.
    beta0 : array_like
        As for :func:`jenkins_no_sliding_ratio`.

    Returns
    -------
    jax.Array
        `R`; Jenkins' no-sliding limit is `R = r`, the all-sliding limit `R = k`.

    Raises
    ------
    ValueError
        For concrete values out of range; non-numeric, complex or `None` input; shapes
        that do not broadcast (naming both). Under `jit`: NaN.
    """
    beta0 = check_range("beta0", beta0, 0.0, 1.0, required=True)
    check_broadcast(r=r, phi_prime=phi_prime, e_w=e_w, beta0=beta0)
    ratio = stress_ratio(r, phi_prime, e_w)  # checks r, phi_prime, e_w first
    e_w = jnp.asarray(check_range("e_w", e_w, 0.0, 1.0), ratio.dtype)
    return 3.5 * (1.0 + e_w) / (1.0 + beta0) * ratio
