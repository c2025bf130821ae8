r"""Monte Carlo estimate of the effective specularity coefficient (Eq. 35–41, docs/model.md).

Particles approaching the wall are drawn from the isotropic Maxwellian (Eq. 36–38) in units of
`sqrt(Theta)`: tangential velocity `(u + C_y, C_z)` with `u = sqrt(3) r`, and normal
velocity `c_n`. Each one collides once with the wall under the given law, which returns the
tangential momentum it gives the wall, `M_t/m = (2k/7) c_n g(|psi|) e_t`, `psi = 7 |c~_t| /
(k c_n)`, `e_t` the direction of the contact-point velocity (Eq. 33–34); with the planar step of
Eq. 40, `c~_t = u + C_y` is a scalar and `e_t = sign(c~_t)`. The component along the slip,
divided by `m u`, is averaged as in docs/model.md:

.. math::

    \phi' = \frac1u \int_{C_x > 0} N_3(C)\, M_t(C)/m \, dC,

the half-range average that is *not* renormalised (`int_0^inf N = 1/2`). The normal speeds are
drawn from the flux-weighted (Rayleigh) density `t exp(-t^2/2)` of the particles that reach the
wall, so each collision carries the weight `1/(sqrt(2 pi) c_n)`: the estimator per particle,
`(2k/7) g(|psi|) (e_t . e_u) / (sqrt(2 pi) u)`, is bounded. For `u >= 1` antithetic pairs
`C_y -> -C_y` are averaged; for `u < 1` the shift `u` is moved into a likelihood-ratio weight,
`E[f(u + C_y)] = E[f(C_y) exp(u C_y - u^2/2)]`, which with the same pairing gives
`f(C) exp(-u^2/2) sinh(u C_y)/u`: regular as `u -> 0` (the score-function limit `E[f C_y]`,
Stein's identity) where the antithetic difference `f(u + C_y) + f(u - C_y)` is lost to
rounding.
"""

from __future__ import annotations

import math

import jax
import jax.numpy as jnp
from jax.typing import ArrayLike

from jaxbc._src.collision import CollisionLaw, law_kind
from jaxbc._src.domain import (
    as_float,
    check_choice,
    check_number,
    check_range,
    in_float32,
    nan_where,
)
from jaxbc._src.methods.base import no_sliding_limit
from jaxbc._src.methods.coefficient import law_and_k

__all__ = ["effective_specularity_mc"]

_INV_SQRT_2PI = 1.0 / math.sqrt(2.0 * math.pi)
_LR_BELOW = 1.0  # u below which the likelihood-ratio estimator is used


def _impulse_per_cn(law, k, c_n, slip):
    """`|M_t| / (m c_n) = (2k/7) g(7 |c~_t| / (k c_n))` (Eq. 21, 34) for one collision."""
    # (|slip| / k) (7 / c_n), not 7 |slip| / (k c_n): k c_n overflows for k near the largest
    # float (inf / inf = NaN at r = 3.4e37, k = 3.4e38 in float32)
    return (2.0 / 7.0) * k * law.g((jnp.abs(slip) / k) * (7.0 / c_n))


@in_float32
def effective_specularity_mc(
    key: jax.Array,
    r: ArrayLike,
    k: ArrayLike | None = None,
    *,
    law: str | CollisionLaw = "rigid",
    kinematics: str = "planar",
    n_samples: int = 1_000_000,
) -> tuple[jax.Array, jax.Array]:
    r"""Monte Carlo estimate of `phi'(r, k)` with its standard error (Eq. 35–41).

    Samples `n_samples` impacting particles (in antithetic pairs), applies the single
    collision law to each (Eq. 14–26, 33–34), and averages the tangential momentum given to the
    wall as in docs/model.md. An independent check of :func:`jaxbc.quadrature.phi_prime_quadrature`.

    Parameters
    ----------
    key : jax.Array
        A `jax.random` key.
    r : array_like
        Normalised slip `u / sqrt(3 Theta)` (scalar; `vmap` for many).
    k : array_like, optional
        `k = (7/2) mu (1 + e_w)` (Eq. 15), with `law` given by name; a law instance
        carries its own `k` (then leave `k` out).
    law : {"rigid", "wu"} or collision law pytree
        A name, or any object with `mu`, `e_w` and an impulse-ratio method `g(psi)`.
    kinematics : {"planar", "full"}
        `"planar"`: the step `|(u + C_y, C_z)| ~ |u + C_y|` of Eq. 40; `"full"`: 3-D
        velocities, the impulse along the 2-D contact-point velocity.
    n_samples : int
        Number of particles, `>= 1` (rounded up to even; 0 gives NaN).

    Returns
    -------
    estimate, stderr : jax.Array
        The estimate of `phi'` and its standard error (one standard deviation), scalars in
        the floating dtype of `r` and `k`; both 0 for `k = 0`, NaN for NaN input.

    Raises
    ------
    ValueError
        For an unknown law or kinematics, `k` missing with a law name or given with a law
        instance, non-numeric `r`, concrete `k < 0`. Under `jit`: NaN.
    TypeError
        For a non-scalar `r` or `k` whose shape does not broadcast with the samples (use
        `vmap`).
    """
    check_choice("kinematics", kinematics, ("planar", "full"))
    law, k = law_and_k(law, k)
    check_number("r", r)
    k = check_range("k", k, 0.0)
    r, k = as_float(r, k)
    dtype = r.dtype
    n_pairs = (int(n_samples) + 1) // 2
    k_n, k_y, k_z = jax.random.split(key, 3)
    # flux-weighted normal speeds (Rayleigh), tangential fluctuations (standard normal)
    tiny = jnp.finfo(dtype).tiny
    c_n = jnp.sqrt(-2.0 * jnp.log(jax.random.uniform(k_n, (n_pairs,), dtype, tiny, 1.0)))
    c_y = jax.random.normal(k_y, (n_pairs,), dtype)
    c_z = jax.random.normal(k_z, (n_pairs,), dtype)
    u = math.sqrt(3.0) * jnp.abs(r)
    k_inf = jnp.isinf(k)
    ks = jnp.where((k > 0) & ~k_inf, k, 1.0)

    def along_u(du, cy):
        """Component along the slip of the impulse of a particle with `C_y = du + cy`."""
        wy = du + cy
        if kinematics == "planar":
            return _impulse_per_cn(law, ks, c_n, wy) * jnp.sign(wy)
        speed = jnp.hypot(wy, c_z)
        cos = jnp.where(speed > 0, wy / jnp.where(speed > 0, speed, 1.0), 0.0)
        return _impulse_per_cn(law, ks, c_n, speed) * cos

    # Small u: likelihood ratio. E[f(u + C)] = E[f(C) exp(u C - u^2/2)], and with the pair
    # C -> -C (f odd in C_y) the estimator f(C) exp(-u^2/2) sinh(u C)/u is regular at u -> 0
    # (f(C) C there, Stein's identity); the antithetic difference f(u + C) + f(u - C) below
    # cancels to rounding noise once u << 1 (biased, with a vanishing error bar).
    # Large u: the weights exp(u C) have variance exp(u^2), the antithetic pair does not.
    small = u < _LR_BELOW
    ul = jnp.where(small, u, 0.0)
    x = ul * c_y
    xs = jnp.where(jnp.abs(x) < 1e-4, 1.0, x)
    sinhc = jnp.where(jnp.abs(x) < 1e-4, 1.0 + x * x / 6.0, jnp.sinh(xs) / xs)
    lr = along_u(0.0, c_y) * c_y * sinhc * jnp.exp(-0.5 * ul * ul)
    ua = jnp.where(small, 1.0, u)
    anti = 0.5 * (along_u(ua, c_y) + along_u(ua, -c_y)) / ua
    per_pair = jnp.where(small, lr, anti)
    per_pair = _INV_SQRT_2PI * per_pair  # the flux weight 1/(sqrt(2 pi) c_n) times c_n
    # scaled moments: at k ~ 1e-300 the squares in the variance underflow to a zero error bar
    scale = jnp.max(jnp.abs(per_pair))
    scale = jnp.where((scale > 0) & jnp.isfinite(scale), scale, 1.0)
    scaled = per_pair / scale
    est = jnp.mean(scaled) * scale
    err = jnp.std(scaled) * scale / math.sqrt(n_pairs)
    nan = jnp.isnan(r) | jnp.isnan(k)
    est = nan_where(nan, jnp.where(k > 0, est, 0.0))
    err = nan_where(nan, jnp.where(k > 0, err, 0.0))
    # k = inf: no collision slides, the limit g'(0) of every method (exact: the antithetic pair
    # of a linear impulse has no variance); with r = inf there is no limit (NaN)
    r_inf = jnp.isinf(r)
    limit = nan_where(r_inf, no_sliding_limit(law_kind(law)))
    est = jnp.where(k_inf, limit, est)
    err = jnp.where(k_inf, nan_where(r_inf, 0.0), err)
    # r = +-inf, finite k: the limit 0 of every method (the full kinematics gave inf/inf there)
    fin_k = r_inf & ~k_inf & ~jnp.isnan(k)
    est = jnp.where(fin_k, 0.0, est)
    err = jnp.where(fin_k, 0.0, err)
    return est, err
