"""The paper's working expressions for `phi'` (Eq. 42 = A5, Eq. 43, Eq. 44) and MFiX's form.

These are approximations of the exact rigid-body, planar `phi'` (:mod:`jaxbc.exact`):

* Eq. 42/A5 is a truncated series in `k`; usable for `k < 1` only (its error grows with
  `k` like `k^6`: 1.2e-6 at `k = 0.1`, 1.5% at `k = 0.5`, 42% at `k = 0.9`).
* Eq. 43 is a linear/hyperbolic blend joined with equal slope (a jump in curvature), fed by
  `phi'_0` from the polynomial fit Eq. 44 (valid for `0 < k < 10`) or supplied by the user
  (MFiX's keyword `PHIP0`). MFiX's `PHIP_JJ` replaces Eq. 44 by `2k/(7 pi)` for `k <= 0.2`.
"""

from __future__ import annotations

import math

import jax
import jax.numpy as jnp
from jax.typing import ArrayLike

from jaxbc._src.domain import in_float32
from jaxbc._src.methods.special import erf_over_x

__all__ = [
    "EQ44_COEFFICIENTS",
    "MFIX_LINEAR_SLOPE",
    "phi0_eq44",
    "phi_prime_fit",
    "phi_prime_series",
]

EQ44_COEFFICIENTS = (
    -0.0012596340709032689,
    0.10645510095633175,
    -0.04281476447854031,
    0.009759402181229842,
    -0.0012508257938705263,
    0.00008369829630479206,
    -0.000002269550565981776,
)
"""Eq. 44's seven coefficients `a_0, ..., a_6` of `phi'_0(k) = sum_j a_j k^j`, constant term
first, at the full precision MFiX carries.

Value:

    (-0.0012596340709032689,
     0.10645510095633175,
     -0.04281476447854031,
     0.009759402181229842,
     -0.0012508257938705263,
     8.369829630479206e-05,
     -2.269550565981776e-06)
"""
MFIX_LINEAR_SLOPE = 0.09094568176225006
"""MFiX's slope of `phi'_0` for `k <= 0.2`, as MFiX carries it (`2/(7 pi)` to 5e-11).

Value: `0.09094568176225006`."""
_SQRT_6PI = math.sqrt(6.0 * math.pi)


@in_float32
def phi0_eq44(
    k: ArrayLike, coefficients=EQ44_COEFFICIENTS, *, small_k_linear: bool = True
) -> jax.Array:
    """`phi'_0(k)`, the `r -> 0` value of `phi'`, by the polynomial fit Eq. 44.

    Parameters
    ----------
    k : array_like
        `(7/2) mu (1 + e_w)`; the fit was made on `0 < k < 10`.
    coefficients : sequence
        Polynomial coefficients, constant term first (default: Eq. 44). Differentiable, so a
        refit can pass its own.
    small_k_linear : bool
        Use `2k/(7 pi)` for `k <= 0.2` as MFiX does (Eq. 44 is negative at `k = 0`).

    Returns
    -------
    jax.Array
        `phi'_0` with the shape of `k`, in its floating dtype (an integer `k` gives the
        default float; coefficients passed as arrays take part in the type promotion).

    Raises
    ------
    TypeError
        For non-numeric `k` or coefficients (from `jax.numpy`). There is no domain check:
        `k` outside `(0, 10)` is extrapolated (the polynomial turns negative beyond about
        `k = 10`, and negative `k` gives a negative value); NaN propagates. The checked
        entry point is `jaxbc.effective_specularity(..., method="fit")`, which refuses
        `k > 10` without `phi0`.
    """
    k = jnp.asarray(k)
    poly = jnp.zeros_like(k)
    for c in reversed(tuple(coefficients)):
        poly = poly * k + c
    if small_k_linear:
        poly = jnp.where(k <= 0.2, MFIX_LINEAR_SLOPE * k, poly)
    return poly


@in_float32
def phi_prime_fit(r: ArrayLike, k: ArrayLike, phi0: ArrayLike | None = None) -> jax.Array:
    """`phi'` by the working expression Eq. 43, as MFiX's `PHIP_JJ` evaluates it.

    `phi' = phi0 - 7 sqrt(6 pi) phi0^2 r / (8k)` for `r <= 4k / (7 sqrt(6 pi) phi0)`,
    else `2k / (7 sqrt(6 pi) r)` (all sliding). Even in `r`.

    Parameters
    ----------
    r, k : array_like
        Normalised slip and `k`.
    phi0 : array_like, optional
        `phi'_0`, meaningful for `0 <= phi0 <= 1/7`; default Eq. 44 with MFiX's small-`k`
        branch (:func:`phi0_eq44`). `r`, `k` and `phi0` broadcast.

    Returns
    -------
    jax.Array
        `phi'` in the broadcast shape and the promoted floating dtype of the inputs; 0 where
        `k = 0` and as `r -> +-inf`. NaN in `r` or `k` propagates.

    Raises
    ------
    TypeError
        For non-numeric input (from `jax.numpy`). There is no domain check: negative `k`
        or `phi0` give meaningless values, and a NaN `phi0` selects the sliding branch
        (a finite value) rather than propagating. The checked entry point is
        `jaxbc.effective_specularity(..., method="fit")` (:class:`jaxbc.methods.Fit`).
    """
    # |r| with derivative 0 at r = 0 (Eq. 43 has a corner there; 0 is the even subgradient)
    r = jnp.where(r == 0, 0.0, jnp.abs(r))
    phi0 = phi0_eq44(k) if phi0 is None else jnp.asarray(phi0)
    kz = k == 0
    first = r * (7.0 * _SQRT_6PI * phi0) <= 4.0 * k  # r <= 4k/(7 sqrt(6pi) phi0), no division
    # each branch sees only the arguments where it is used (double where): the other branch's
    # 1/r^2 or 1/k^2 would make 0 * inf = NaN gradients at r or k near 0
    k_safe = jnp.where(kz | ~first, 1.0, k)
    r_safe = jnp.where(kz | first, 1.0, r)
    linear = phi0 - 7.0 * _SQRT_6PI * phi0 / 8.0 * _ratio(phi0 * r, k_safe)
    sliding = 2.0 / (7.0 * _SQRT_6PI) * _ratio(k, r_safe)
    # k = 0: the value 0 with Eq. 43's slope in k there (sliding branch for r > 0, MFiX's
    # 2/(7 pi) at r = 0), so that d/dk is the limit, not 0; phi' = 0 for every r there, so
    # d/dr = 0 (stop_gradient: the slope's own 1/r^2 would give 0 * inf)
    tiny = jnp.finfo(jnp.result_type(r, k, float)).tiny
    r_z = jnp.where(kz, jnp.maximum(r, tiny), 1.0)
    slope = jnp.where(r > 0, 2.0 / (7.0 * _SQRT_6PI) / r_z, MFIX_LINEAR_SLOPE)
    at_zero = k * jax.lax.stop_gradient(slope)
    return jnp.where(kz, at_zero, jnp.where(first, linear, sliding))  # NaN propagates


@jax.custom_jvp
def _ratio(x, y):
    """`x / y` for `y > 0`, differentiated as `(dx - (x/y) dy) / y`: finite where the
    quotient is, unlike `x dy / y^2` (`y^2` underflows below 1e-154)."""
    return x / y


@_ratio.defjvp
def _ratio_jvp(primals, tangents):
    x, y = primals
    dx, dy = tangents
    q = x / y
    return q, (dx - q * dy) / y


@in_float32
def phi_prime_series(r: ArrayLike, k: ArrayLike) -> jax.Array:
    """`phi'` by the paper's analytic approximation Eq. 42 (= Eq. A5), as printed.

    A series in `k` truncated at `k^5`: good for small `k`, off by tens of percent as
    `k -> 1` and useless beyond (the paper recommends Eq. 43 there). Written with
    `erf(x)/x` so that `r = 0` is its limit, not 0/0.

    Parameters
    ----------
    r : array_like
        Normalised slip `u / sqrt(3 Theta)`; even, `r = +-inf` gives the limit 0.
    k : array_like
        `(7/2) mu (1 + e_w)`; meaningful for `0 <= k < 1`. `r` and `k` broadcast.

    Returns
    -------
    jax.Array
        `phi'` in the broadcast shape and the promoted floating dtype of `r` and `k`.
        NaN propagates.

    Raises
    ------
    TypeError
        For non-numeric input (from `jax.numpy`). There is no domain check: `k >= 1` is
        evaluated as printed (wrong by tens of percent and more), and the series is odd in
        `k`. The checked entry point is `jaxbc.effective_specularity(..., method="series")`
        (:class:`jaxbc.methods.Series`), which refuses `k < 0` and `k >= 1`.
    """
    r_inf = jnp.isinf(r)
    r = jnp.where(r_inf, 0.0, jnp.abs(r))  # r = +-inf: the limit 0, set at the end
    c2 = 1.0 / (1.0 + k * k)
    a = math.sqrt(1.5)
    # exp(-1.5 r^2) underflows for r > 31 (float64) long before the polynomial's r^4 overflows
    # (r > 1e77: inf * 0 = NaN); the capped r gives the same 0 with finite gradients
    rc2 = jnp.minimum(r, 40.0) ** 2
    poly = (
        15.0 + 5.0 * k**2 * (-4.0 + 3.0 * rc2) + 3.0 * k**4 * (6.0 - 11.0 * rc2 + 3.0 * rc2 * rc2)
    )
    first = 2.0 * jnp.exp(-1.5 * rc2) * k * math.sqrt(3.0 * math.pi) * poly
    # likewise exp(-1.5 c^2 r^2): its argument capped where the factor is 0 to rounding anyway
    rg = jnp.minimum(r, 1e10)  # r^2 itself overflows (inf * 0 in the gradient in k)
    gauss = jnp.exp(-jnp.minimum(1.5 * c2 * rg * rg, 800.0))
    # 15 sqrt2 pi (erf(a r) k - c exp(-1.5 c^2 r^2) erf(a k c r)) / r, with erf(y)/y:
    second = (
        15.0
        * math.sqrt(2.0)
        * math.pi
        * a
        * k
        * (erf_over_x(a * r) - c2 * gauss * erf_over_x(a * k * jnp.sqrt(c2) * r))
    )
    return jnp.where(r_inf, 0.0, (first + second) / (105.0 * math.sqrt(3.0) * math.pi**1.5))
