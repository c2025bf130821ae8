r"""Exact effective specularity coefficient, rigid-body law, planar step (Eq. 39–41).

docs/model.md gives the closed form

.. math::

    \phi'(r,k) = \tfrac27\Big[2T(cv,k) + \big(k\,\mathrm{erf}(v/\sqrt2)/\sqrt{2\pi}
                 - N(cv)\,\mathrm{erf}(kcv/\sqrt2)/c\big)/v\Big],
    \qquad v=\sqrt3 r,\; c = 1/\sqrt{1+k^2}.

Evaluated as written it is 0/0 at `r = 0` and loses `log10(k)` digits to cancellation at
large `k`. We evaluate the same function through an equivalent positive integral. From
`d(v phi')/dv = (4/7) T(cv, k)` and Owen's `T(h,a) = (1/2pi) int_0^{asinh a}
exp(-h^2 cosh^2 u / 2) sech u du` (the substitution `x = sinh u`),

.. math::

    \phi'(r,k) = \frac{1}{7\sqrt\pi}\int_0^{\operatorname{asinh} k}
                 E(z\cosh u)\,\operatorname{sech}u\,du,
    \qquad E(w) = \frac{\operatorname{erf} w}{w},\; z = \frac{v c}{\sqrt2}.

`w = z cosh u` runs from `z` to `x = v/sqrt2`. The integral is split where `w` crosses
1 and `X` (`erfc(X)` below rounding):

1. `w <= 1`: the Taylor series of `E` integrated term by term against the positive moments
   `J_n = int cosh^(2n-1) u du` (a stable upward recursion); no cancellation.
2. `1 <= w <= X`: Gauss–Legendre in `u` (the integrand is smooth over a width `<= 2.6`).
3. `w >= X`: `E(w) = 1/w` to rounding, so the piece is `(tanh U - tanh u_X) / z`, written
   without cancellation.

The derivatives are elementary and computed in the same pass (`custom_jvp`):
`dI/dU = E(x) c` and `dI/dz = int E'(z cosh u) du` over the same three pieces.
"""

from __future__ import annotations

import math

import jax
import jax.numpy as jnp
import numpy as np

from jaxbc._src.domain import as_float, check_number, check_range, in_float32, nan_where
from jaxbc._src.methods.special import erf_over_x, erfc_pieces, sqrt_pos

__all__ = ["phi_prime_exact", "phi_prime_exact_and_partials"]

_SQRT_PI = math.sqrt(math.pi)
_TWO_OVER_SQRT_PI = 2.0 / _SQRT_PI


def _settings(dtype):
    """(series terms, Gauss–Legendre nodes, cut-off X) reaching rounding in `dtype`."""
    if jnp.finfo(dtype).bits >= 64:
        return 18, 20, 6.0
    return 11, 12, 4.0


def _integral(r, k, derivative=True, rolled=False):
    """`I`, `dI/dz` at fixed `U` (odd in `r`), `z dI/dz` and `c`, with `x = sqrt(3/2) |r|`,
    `z = x c`; `k >= 0`.

    Where the whole range lies in region 1 (`x <= 1`, `r = 0` included) the series runs on
    the signed `z`: `dI/dz` is then an odd polynomial in `r`, so its derivatives at `r = 0` are
    right (through `|r|` and `sign(r)` the curvature there would be 0)."""
    dtype = r.dtype
    ra = jnp.abs(r)
    n_series, n_gl, X = _settings(dtype)
    one = jnp.ones((), dtype)
    hyp = jnp.hypot(one, k)
    c = 1.0 / hyp
    x = math.sqrt(1.5) * ra
    z = math.sqrt(1.5) * (ra / hyp)  # not ra * c: c underflows when k is near the largest float
    U = jnp.arcsinh(k)

    # Region 1: w = z cosh u <= 1, i.e. u in [0, ua].
    all_small = x <= 1.0  # z cosh U = x, so the whole range is in region 1
    has1 = all_small | (z < 1.0)
    z_signed = math.sqrt(1.5) * (r / hyp)
    z_safe = jnp.where(all_small, z_signed, jnp.where(has1, z, 0.5))
    # The split points enter both neighbouring pieces: each is computed once, without
    # cancellation ((1-z)(1+z), not 1-z^2), so the pieces meet consistently to rounding.
    sq1 = sqrt_pos((1.0 - z_safe) * (1.0 + z_safe))  # z sinh(ua), ua = acosh(1/z)
    p = jnp.where(all_small, x, one)  # z cosh(ua)
    zs = jnp.where(all_small, z_signed * k, sq1)  # z sinh(ua)
    K = jnp.where(all_small, jnp.arctan(k), jnp.arctan2(sq1, z_safe))  # J_0 = gd(ua)
    z2 = z_safe * z_safe
    p2 = p * p
    # The series is computed scaled by `2^-e`, `K = m 2^e` (`frexp`): exact, so the same
    # numbers as unscaled wherever those are normal, while its terms, of order `k x^(2n)`, fall
    # below the normal range at `k ~ 1e-300` and were flushed to zero on CPU (`phi'` flat at
    # `phi'(0, k)`, 2e-9 off at `r = 6.3e-5`, issue 23).
    e = jnp.maximum(jnp.frexp(K)[1], jnp.finfo(dtype).minexp + 2)  # K = 0 or subnormal: bounded
    down, up = jnp.ldexp(one, -e), jnp.ldexp(one, e)  # powers of two
    zs_d = zs * down
    # n = 1: K_1 / z = z sinh(ua); the terms n >= 2 by the recursion, unrolled (one fused
    # loop per point for large arrays) or, `rolled`, as a scan (a small program: a solver's
    # wall, a few points)
    coefs = [(-1.0) ** n / (math.factorial(n) * (2 * n + 1)) for n in range(1, n_series)]
    Kz = zs_d  # K_n / z, times 2^-e
    s = K * down + coefs[0] * (Kz * z_safe)
    ds = (coefs[0] * 2) * Kz  # d/dz of the series, divided by nothing: uses K_n / z directly
    p_pow = jnp.ones_like(x)  # p^(2n-2)
    steps = [
        (float(2 * n - 2), float(2 * n - 1), coefs[n - 1], coefs[n - 1] * 2 * n)
        for n in range(2, n_series)
    ]

    def term(carry, step):
        s, ds, Kz, p_pow = carry
        a_n, b_n, c_n, d_n = step
        p_pow = p_pow * p2
        Kz = (p_pow * zs_d + a_n * z2 * Kz) / b_n
        return (s + c_n * (Kz * z_safe), ds + d_n * Kz, Kz, p_pow), None

    carry = (s, ds, Kz, p_pow)
    if rolled:
        table = jnp.asarray(np.array(steps).T, dtype)
        carry, _ = jax.lax.scan(term, carry, tuple(table))
    else:
        for step in steps:
            carry, _ = term(carry, step)
    s, ds = carry[0] * up, carry[1] * up
    I1 = jnp.where(has1, _TWO_OVER_SQRT_PI * s, 0.0)
    dI1 = jnp.where(has1, _TWO_OVER_SQRT_PI * ds, 0.0)

    # Region 2: 1 <= w <= X. With y = u + log z, w = (e^y + z^2 e^-y)/2 and sech u = z/w,
    # so nothing overflows however small z is.
    zp = jnp.where(z > 0, z, one)
    sqX = sqrt_pos((X - zp) * (X + zp))  # z sinh(ub), ub = acosh(X/z)
    # y at u = U. For k < 1 from z itself, U + log z: region 2 then has z < 1 < x only for
    # x < 1/c, so |log z| < 0.35 and the end is exact to ~eps U (log(x (1 + k c)) has an
    # absolute error ~eps, from rounding its argument and from z != x c in the last bit,
    # i.e. a relative error ~eps/U = eps/k of I: 5e-6 in float32 at r = 0.82, k = 0.044).
    xp = jnp.where(x > 0, x, one)
    y_top = jnp.where(k < 1.0, U + jnp.log(zp), jnp.log(xp * (1.0 + k * c)))
    ya = jnp.where(z < 1.0, jnp.log1p(sq1), jnp.log(zp))
    yb = jnp.where(x <= X, y_top, jnp.where(z < X, jnp.log(X + sqX), jnp.log(zp)))
    # Widths that start at u = 0 are computed directly (U, or asinh(sinh ub)), not as
    # differences of logarithms; the piece exists where its width is positive (not yb > ya:
    # for k < eps, U + log z rounds to log z and the whole integral, ~U E(z), was lost).
    width = jnp.where(z >= 1.0, jnp.where(x <= X, U, jnp.arcsinh(sqX / zp)), yb - ya)
    # width 0 at k = 0 (1 <= z < X) kept: the piece is 0 there but its derivative in k is not
    has2 = (~all_small) & (z > 0) & ((width > 0) | ((width == 0) & (z < X)))
    ya = jnp.where(has2, ya, 0.0)
    half = jnp.where(has2, 0.5 * width, 0.0)
    zz = jnp.where(has2, z, one)
    t, wts = np.polynomial.legendre.leggauss(n_gl)
    nodes = jnp.asarray(np.stack([t, wts], axis=1), dtype)

    def node(carry, tw):
        # A scan keeps the program small (fast compilation) and each node one fused loop.
        acc, dacc = carry
        ey = jnp.exp(ya + half * (1.0 + tw[0]))
        w = 0.5 * (ey + zz * zz / ey)  # in [1, X] (exactly 1 where the piece is empty)
        gauss, erfc_w = erfc_pieces(w)
        erf_w = 1.0 - erfc_w
        iw = 1.0 / w
        acc = acc + tw[1] * erf_w * iw * iw
        if derivative:  # loop-carried values are not pruned by XLA, so skip them here
            dacc = dacc + tw[1] * (_TWO_OVER_SQRT_PI * gauss - erf_w * iw) * iw
        return (acc, dacc), None

    (I2, dI2), _ = jax.lax.scan(node, (jnp.zeros_like(x), jnp.zeros_like(x)), nodes)
    I2 = half * zz * I2
    dI2 = half * dI2

    # Region 3: w >= X, E(w) = 1/w; piece = (tanh U - tanh ub) / z.
    a = k / hyp  # tanh U
    b = sqX / X  # tanh ub, from the same sqX as region 2's width: the pieces meet exactly
    # a - b directly unless it cancels; then (a^2 - b^2)/(a + b) = (z^2/X^2 - c^2)/(a + b).
    direct = (a - b) / zp
    alg = (zp - c * X) * (zp + c * X) / (X * X * jnp.where(a + b > 0, a + b, one) * zp)
    I3 = jnp.where(x > X, jnp.where(b <= 0.5 * a, direct, alg), 0.0)
    dI3 = -I3 / jnp.where(x > X, zp, one)

    dIdz = dI1 + dI2 + dI3
    # regions 1-2 are empty where z >= X; z may be inf
    z_dIdz = jnp.where(z >= X, -I3, jnp.where(all_small, z_signed, z) * dIdz)
    dIdz = jnp.where(all_small, dIdz, jnp.sign(r) * dIdz)
    return I1 + I2 + I3, dIdz, z_dIdz, c


def _value_and_partials(r, k, derivative=True):
    # k = inf (no collision slides) is the limit 1/7 for every finite r, with zero partials;
    # evaluated at k = 1 and replaced (the integral itself would give inf - inf). r = inf with
    # k = inf has no limit (phi' depends on r/k there, docs/model.md): NaN.
    k_inf = jnp.isinf(k)
    k = jnp.where(k_inf, 1.0, k)
    I, dIdz, z_dIdz, c = _integral(r, k, derivative)
    norm = 1.0 / (7.0 * _SQRT_PI)
    phi = jnp.where(k_inf, nan_where(jnp.isinf(r), 1.0 / 7.0), norm * I)
    phi = nan_where(jnp.isnan(r) | jnp.isnan(k), phi)
    dphi_dr = jnp.where(k_inf, 0.0, norm * math.sqrt(1.5) * c * dIdz)
    e_x = erf_over_x(math.sqrt(1.5) * r)  # even: smooth through r = 0
    dphi_dk = jnp.where(k_inf, 0.0, norm * c * (c * e_x - (k * c) * z_dIdz))
    return phi, dphi_dr, dphi_dk


def partials_finite(r, k, with_r: bool = True, with_k: bool = False):
    """`(phi', d phi'/dr, d phi'/dk)` (`None` where not asked for) for finite `r` and
    `k >= 0`, in one pass of the integral with its series as a scan: the small program of a
    solver's wall (the caller sets the limits at infinity and NaN)."""
    I, dIdz, z_dIdz, c = _integral(r, k, derivative=with_r or with_k, rolled=True)
    norm = 1.0 / (7.0 * _SQRT_PI)
    dr = dk = None
    if with_r:
        dr = (norm * math.sqrt(1.5)) * c * dIdz
    if with_k:
        dk = norm * c * (c * erf_over_x(math.sqrt(1.5) * r) - (k * c) * z_dIdz)
    return norm * I, dr, dk


_CHUNK = 2048
_GROUPS = 8  # a leading axis of 8 contiguous groups: a flat array sharded over 1, 2, 4 or 8
# devices keeps its sharding through the blocking below (no all-gather).


def _chunked(fn, r, k):
    """Apply the elementwise `fn` in cache-sized blocks (1.6-2.2x faster on CPU).

    XLA materialises each quadrature node's intermediates; in blocks they stay in cache. The
    blocks are taken inside `_GROUPS` contiguous groups and the loop runs over the blocks of
    all groups at once, so arrays sharded along their flattened axis stay sharded.
    """
    n = r.size
    g = _GROUPS if n % _GROUPS == 0 else 1
    m = n // g
    if m <= _CHUNK:
        return fn(r, k)
    mp = -(-m // _CHUNK) * _CHUNK

    def to_blocks(a):
        a = jnp.pad(a.reshape(g, m), ((0, 0), (0, mp - m)))
        return jnp.moveaxis(a.reshape(g, mp // _CHUNK, _CHUNK), 1, 0)

    def from_blocks(o):
        return jnp.moveaxis(o, 0, 1).reshape(g, mp)[:, :m].reshape(r.shape)

    out = jax.lax.map(lambda rk: fn(*rk), (to_blocks(r), to_blocks(k)))
    return jax.tree_util.tree_map(from_blocks, out)


@jax.custom_jvp
def _phi(r, k):
    return _chunked(lambda a, b: _value_and_partials(a, b, derivative=False)[0], r, k)


@_phi.defjvp
def _phi_jvp(primals, tangents):
    r, k = primals
    dr, dk = tangents
    phi, pr, pk = _chunked(_value_and_partials, r, k)
    return phi, pr * dr + pk * dk


# Compiled once per shape and dtype: an eager call would otherwise dispatch (and compile) each
# of the few hundred operations separately. Inside a user's jit these are simply inlined.
_phi_compiled = jax.jit(_phi)
_partials_compiled = jax.jit(lambda r, k: _chunked(_value_and_partials, r, k))


def phi_prime_exact_unchecked(r, k):
    """:func:`phi_prime_exact` for float arrays already checked (`effective_specularity`)."""
    return _phi_compiled(*jnp.broadcast_arrays(r, k))


def _checked(r, k):
    """`r`, `k` as floating arrays of one broadcast shape; `k < 0` refused (NaN traced)."""
    check_number("r", r)
    k = check_range("k", k, 0.0)
    return jnp.broadcast_arrays(*as_float(r, k))


@in_float32
def phi_prime_exact(r, k):
    r"""Exact effective specularity coefficient `phi'(r, k)`, rigid body, planar step.

    The closed form of docs/model.md (Eq. 39–41 integrated exactly; the paper's Eq. 42/A5 is its
    small-`k` series), evaluated to rounding for every `r` and `k >= 0`.

    Parameters
    ----------
    r : array_like
        Normalised slip `u / sqrt(3 Theta)`; `phi'` is even in `r`; `r = +-inf` gives 0.
    k : array_like
        `(7/2) mu (1 + e_w)`, `k >= 0` (not checked here; see `effective_specularity`).

    Returns
    -------
    jax.Array
        `phi'` in `[0, 1/7]`, in the floating dtype of the inputs, of their broadcast shape.

    Raises
    ------
    ValueError
        If `r` or `k` is not numeric, concrete `k < 0` (under `jit`: NaN), or the
        shapes do not broadcast. `k = inf` gives the limit `1/7` (NaN with `r = +-inf`, where
        there is no limit); NaN propagates. Relative accuracy holds while `phi'` is a normal
        number (`k` above about 1e-306 in float64, 1e-36 in float32).
    """
    r, k = _checked(r, k)
    return _phi_compiled(r, k)


@in_float32
def phi_prime_exact_and_partials(r, k):
    """`(phi', d phi'/dr, d phi'/dk)` in one pass, elementwise (what the JVP rule uses).

    Cheaper than two reverse-mode passes when a solver needs both partial derivatives at many
    wall faces. Arguments as for :func:`phi_prime_exact`.

    Parameters
    ----------
    r : array_like
        Normalised slip `u / sqrt(3 Theta)`, any real value (`+-inf` gives `phi' = 0`).
    k : array_like
        `(7/2) mu (1 + e_w)`, `k >= 0` (not checked here; see `effective_specularity`).

    Returns
    -------
    tuple of jax.Array
        `(phi', d phi'/dr, d phi'/dk)`, each of the broadcast shape of `r` and `k` and in
        their floating dtype. `phi'` is even in `r`, so `d phi'/dr` is odd (0 at
        `r = 0`); `d phi'/dk >= 0`.

    Raises
    ------
    ValueError
        As for :func:`phi_prime_exact`.
    """
    r, k = _checked(r, k)
    return _partials_compiled(r, k)
