r"""Wall models: `phi'(r)` of one wall as a short piecewise Chebyshev series.

A wall has fixed friction and restitution, so its effective specularity coefficient is a
function of the normalised slip `r` alone. `wall_model` builds it once from
the accurate method (the exact closed form of Eq. 39–41 for the rigid body with the planar step,
quadrature otherwise) and `WallModel` evaluates it at the cost of a short
polynomial.

**Two scales.** `phi'` is even, smooth (entire in `r`) and decays like `c_1 / r`
(`c_1 = 2k/(7 sqrt(6 pi))` for every law with `g -> 1`). It varies where `x = sqrt(3/2) |r|` is
of order 1 and again where `z = x / sqrt(1 + k^2)` is of order 1; between the two it is a slowly
varying function of `1/r` (for large `k` the plateau `1/7`, the all-non-sliding wall). With
`k_s` (`k` stretched by `psi_sat/7` for laws that saturate late), the tail start
`R_T = 5.5 sqrt(1 + k_s^2)` (beyond it the terms `exp(-3 r^2 / (2 (1 + k_s^2)))` are below
rounding) and `a = 1.5 sqrt(1 + k_s^2)`:

- `|r| < R_T`: `[0, R_T]` is cut into `P` pieces with ends `r_p = tau^-1(p s_T / P)`, equal
  in `tau(|r|)`, a stand-in for `log2(1 + |r|)` read from the bits of the float `1 + |r|`
  (its exponent plus a quadratic in its mantissa: `_tau`), `s_T = tau(R_T)`. `tau` is
  `|r|/ln 2` near 0 and `log2 |r|` far away, so pieces equal in it resolve both scales for
  every `k` from 0 to `K_MAX` with the same `P`: the pieces adapt to the wall (their ends
  are data, from `s_T`), their number does not, and a point finds its piece by arithmetic,
  `floor(tau P / s_T)`. The local variable, on piece `p >= 1`, is the Moebius map
  `x = h_p (|r| - g_p)/(|r| + g_p)` with `g_p = sqrt(r_p r_{p+1})` (a division per point): it
  sends `[r_p, r_{p+1}]` onto `[-1, 1]` and `r = 0`, `r = inf`, where a function of `log |r|`
  is singular, to `x = -+h_p`: Bernstein-ellipse parameter 8.4 for a piece of ratio
  `r_{p+1}/r_p = 2.6`, against 4.3 for a map affine in `r`. The first piece is a series
  in `x = 2 (r/r_1)^2 - 1` (`phi'` is even in `r`: `d phi'/dr = 0` at `r = 0`). Each piece
  holds `N` Chebyshev coefficients.
- `|r| >= R_T`, the tail: with `q = 1/(1 + |r|/a)`, `phi'/q` is a smooth function of `q` on
  `[0, q_T]` (finite at `q = 0`, `r = inf`), one more piece of `N` coefficients.

Coefficients are interpolated at the `N` Chebyshev points of the first kind (a DCT: the build
is a matrix product, differentiable in the law's parameters). The sizes `(P, N)` depend on
`rtol` alone (`SIZES`), so every wall built for one
`rtol` has the same array shapes: one compiled build and one compiled evaluator serve them all.

**Evaluation** is one fused elementwise loop of about 60 operations per point at 25 x 14
(docs/wall_models.md counts them): the piece index from `tau` (a dozen integer and float
operations, no search and no `asinh`), one division `d = 1/(|r| + D_p)` that gives the
local variable `x = H_p + K_p d` of the pieces and of the tail alike, and Horner's rule in
powers of `x` over the `N` terms, each coefficient taken from the point's piece by a gather
from the `(P + 1, N)` table. The cost follows `N`, not `P`. Small tables derived from the
model's fields are computed once per call (`_materialise`), not inside each point's gather.
The derivative (a `custom_jvp`) is a series of its own with `N` coefficients per piece (a
fixed linear map of the value's: `dS/dx` in the pieces, `(1 - x) dS/dx - S` in the tail),
each row times its piece's factor of `dx/d|r|`, evaluated by the same loop.

**Certification.** When the law's parameters are concrete, the model, evaluated by its
compiled evaluator as a user evaluates it, is compared with the accurate method on `4 N` points
per piece equally spaced in the Chebyshev angle `theta = arccos x`, plus `q = q_T 10^-j` in the
far tail (`|r|` up to `~4e12 a`; `4e4 a` for user laws) and `r = 0`. The interpolation error is,
to leading order, a multiple of `cos(N theta)`; each point lies within half a step of a check
point, so the sampled maximum is at least `cos(pi N/(2 (4 N - 1)))` (0.92) of the true one and
the sampled maximum divided by that factor bounds the model's deviation from the accurate
method. `max_rel_error` adds the accurate method's own error bound (`REFERENCE_ERRORS`,
measured against mpmath): it bounds the error against the true `phi'`, and it is the one
certified figure of a wall model (the exporters print it). A concrete build whose figure
exceeds `rtol` raises `ValueError`.
"""

from __future__ import annotations

import dataclasses
import functools
import math
from typing import ClassVar

import jax
import jax.numpy as jnp
import numpy as np

from jaxbc._src.collision import k_parameter, law_kind
from jaxbc._src.domain import (
    differs,
    disagreement,
    in_float32,
    is_concrete,
    nan_where,
)
from jaxbc._src.kinematics import check_kinematics
from jaxbc._src.methods.base import Exact, Method, auto_method
from jaxbc._src.methods.exact import phi_prime_exact
from jaxbc._src.methods.quadrature import quadrature_phi_prime
from jaxbc._src.pytree import pytree
from jaxbc._src.tangents import is_zero as _is_zero

__all__ = [
    "DEFAULT_RTOL",
    "FLOORS",
    "K_LINEAR",
    "K_MAX",
    "REFERENCE_ERRORS",
    "SIZES",
    "WallModel",
    "default_rtol",
    "reference_error",
    "wall_model",
]

#: Tail scale `a = ALPHA sqrt(1 + k_s^2)` and tail start `R_T = R_TAIL sqrt(1 + k_s^2)`.
ALPHA = 1.5
R_TAIL = 5.5
_RHO_T = R_TAIL / ALPHA
#: `q = 1/(1 + |r|/a)` at the tail start (the same for every wall).
Q_TAIL = 1.0 / (1.0 + _RHO_T)

#: Largest `k = (7/2) mu (1 + e_w)` a wall model is built for (larger: `ValueError`, NaN
#: coefficients when traced). The sizes of `SIZES` are calibrated on `[0, K_MAX]`.
K_MAX = 1e4

#: `(rtol at least, pieces, terms)`: sizes meeting `rtol` for every `k` in `[0, K_MAX]`, every
#: law and kinematics (`benchmarks/bench_wall_model.py --calibrate`: largest certified errors
#: 1.5e-7, 3.8e-9, 7.1e-12 (rigid, `k` = 1e4), and 4.4e-14 full kinematics / 2.3e-14 rigid
#: planar / 1.4e-12 Wu planar at the floor). The evaluation's cost follows the
#: terms, not the pieces (a gather), so these are many pieces of few terms; fewer terms also
#: amplify rounding less in `d/dr`.
SIZES: tuple[tuple[float, int, int], ...] = (
    (1e-6, 16, 8),
    (1e-8, 16, 10),
    (1e-10, 20, 12),
    (0.0, 24, 14),
)
_CHECK_DENSITY = 4  # check points per node, in every piece (see _sampling_margin)
#: Extra check points `q = q_T 10^-j`, `j = 1..J`, in the far tail (`|r|` up to `~4 a 10^J`).
#: The quadrature for a user law without `psi_sat` loses accuracy at large `r` (7e-11 at
#: `r = 1.6e6`, 2e-2 at `1.6e15` for `g = tanh(psi/7)`), so user laws are checked to
#: `|r| ~ 4e4 a` only; beyond, `r phi'` is constant to `O(1/r^2)` and the smooth tail series
#: cannot depart from its checked values near `q = 0`.
_TAIL_DECADES = {"exact": 12, "known": 12, "user": 4}

#: Quadrature nodes of the accurate method, per kinematics (32 reach ~1e-13 with the full
#: kinematics, against jaxbc/data/law_reference.json; 24 are 2.5e-10 off there).
METHOD_NODES = {"planar": 24, "full": 32}

#: Smallest `rtol` a wall model can certify, float64: the accurate method's own error
#: (`REFERENCE_ERRORS`) plus the interpolation error the largest sizes reach, with a margin.
FLOORS = {"exact": 1e-13, "known": 1e-11, "user": 1e-10}
#: The same in float32 (the float32 accurate methods are 3.8e-7 to 5.1e-7 from mpmath, the
#: models' sampled errors up to 1.6e-6, Wu planar).
_FLOOR_FLOAT32 = 5e-6
#: `rtol` when none is given (`rtol=None`), by the law's floating dtype.
DEFAULT_RTOL = {"float64": 1e-10, "float32": 1e-5}

#: Bound on the accurate method's own relative error, `(kind, kinematics)`, float64: the
#: largest error measured against mpmath with a margin of 1.5-3x (tests/test_wall_model_edges.py
#: checks each against the shipped mpmath tables). Exact: 4.4e-16 (`k` from 1e-300 to 1e4);
#: quadrature, 24 nodes planar: 3.2e-12 (Wu, `r = 5`, `k = 5`; 32 nodes: 2.7e-12); 32 nodes
#: full: 6.7e-14. A user law's quadrature is not measured in general: its bound is stated, half
#: its floor. A wall model's certificate is its sampled error plus this bound (issue 24).
REFERENCE_ERRORS = {
    ("exact", "planar"): 1e-15,
    ("known", "planar"): 5e-12,
    ("known", "full"): 2e-13,
    ("user", "planar"): 5e-11,
    ("user", "full"): 5e-11,
}
_REFERENCE_ERROR_FLOAT32 = 1e-6

#: Below this `k` a wall is linear in `k` to rounding (`phi'(r, k) = k F(r) (1 + O(k^2))`,
#: docs/model.md): its model is that of `k = K_LINEAR` times the gain `k / K_LINEAR`, so
#: that no coefficient falls below the normal range (at `k = 1e-300` they did, and were
#: flushed to zero: 1.2e-7, issue 23). The linearisation's relative error is below
#: `K_LINEAR^2 = 1e-20`.
K_LINEAR = 1e-10


def reference_error(kind, kinematics, dtype) -> float:
    """Bound on the relative error of the accurate method (`REFERENCE_ERRORS`; float32:
    1e-6) for a law of `kind` (`"exact"`, `"known"`, `"user"`) and `kinematics`."""
    if jnp.finfo(dtype).bits < 64:
        return _REFERENCE_ERROR_FLOAT32
    return REFERENCE_ERRORS[(kind, kinematics)]


def _kind(law, kinematics):
    """`"exact"` (the accurate method is :class:`~jaxbc.methods.Exact`), `"known"` (by
    quadrature, the law's `g` a known polynomial: closed-form kernels) or `"user"`."""
    if isinstance(auto_method(law_kind(law), kinematics), Exact):
        return "exact"
    return "user" if getattr(law, "polynomial", None) is None else "known"


def certificate_lines(model) -> list[str]:
    """The certificate of `model` and what it bounds, in two short lines, as the exporters
    print it (one wording for every written report of a model's certificate)."""
    err = float(np.asarray(model.max_rel_error))
    kind = _kind(model.law, model.kinematics)
    ref = reference_error(kind, model.kinematics, np.asarray(model.coef).dtype)
    return [
        f"certified max relative error = {err:.3g}: a bound on the error against the true phi'",
        f"(sampled against {model.method}, plus that method's own error bound {ref:.2g})",
    ]


def _law_name(law):
    kind = law_kind(law)
    return type(law).__name__ if kind == "user" else kind


def _k(law):
    return k_parameter(law.mu, law.e_w)


def _psi_ref(law):
    """`psi` beyond which `g = 1` (as the quadrature uses it): the law's `psi_sat`, else its
    last kink (7 for the rigid body, `psi_crit < 7` for Wu et al.)."""
    ps = getattr(law, "psi_sat", None)
    if ps is None:
        br = getattr(law, "psi_breaks", None)
        br = () if br is None else tuple(br)
        ps = br[-1] if len(br) else None
    return ps


def _accurate(law, kinematics, r, k):
    """The accurate method for this law's shape at `k`: exact (rigid, planar) or quadrature."""
    k = jnp.asarray(k, r.dtype)
    if _kind(law, kinematics) == "exact":
        return phi_prime_exact(r, k)
    return quadrature_phi_prime(r, k, law, kinematics, METHOD_NODES[kinematics])


def _built_k(law, dtype):
    """`(k_b, gain)`: the model is `gain` times the series of `phi'(r, k_b)`,
    `k_b = max(k, K_LINEAR)` and `gain = k / k_b` (exactly 1 for `k >= K_LINEAR`, 0 for
    `k = 0`: the frictionless wall's exact zero)."""
    k = jnp.asarray(_k(law), dtype)
    k_b = jnp.maximum(k, K_LINEAR)
    return k_b, k / k_b


def _geometry(law, dtype):
    """`(a, s_T)` of this wall: the tail scale and `s_T = tau(R_T)` (the pieces' variable at
    the tail start), held fixed in derivatives (the nodes do not move with the law; its
    derivative is that of the values at the nodes). `a` is taken at the tail start as the
    pieces' ends place it, so that `q = Q_TAIL` there."""
    k = jnp.asarray(_k(law), dtype)
    ps = _psi_ref(law)
    if ps is not None:
        k = k * jnp.maximum(jnp.asarray(ps, dtype) / 7.0, 1.0)
    h = jax.lax.stop_gradient(jnp.sqrt(1.0 + k * k))
    s_top = jax.lax.stop_gradient(_tau(R_TAIL * h))
    return (ALPHA / R_TAIL) * _tau_inverse(s_top, jnp), s_top


# --------------------------------------------------------------------------------------------
# Evaluation


#: `L(t) = t (C0 + (1 - C0) t)` on `[0, 1]`: `tau`'s part between powers of two.
_C0 = 4.0 / 3.0


def _tau(ra):
    """`tau(|r|) = e + L(m - 1)` with `1 + |r| = 2^e m`, `1 <= m < 2` (the float's exponent and
    mantissa, read from its bits): a cheap stand-in for `log2(1 + |r|)`, continuous and
    increasing, `tau(0) = 0`, exact at `|r| = 2^e - 1`. `C0 = 4/3` makes
    `d tau / d log(1 + |r|) = L'(t) m` range over `[4/3, 3/2]` (against `[1, 2]` for the
    linear `L`), so pieces equal in `tau` are within 6% of equal in `log(1 + |r|)`: as
    `asinh |r|`, `|r|` near 0 and `log |r|` far away, resolving both scales of every wall.
    `inf` and NaN give `tau` of order 1000 (the tail). Not differentiable (bits): it only
    chooses the piece."""
    y = 1.0 + ra
    fi = jnp.finfo(y.dtype)
    nm = fi.nmant
    ity = jnp.int64 if fi.bits == 64 else jnp.int32
    bits = jax.lax.bitcast_convert_type(y, ity)
    bias = fi.maxexp - 1
    # the exponent as int32 (AVX2 converts int32, not int64, to float in vector registers)
    e = jax.lax.shift_right_logical(bits, ity(nm)).astype(jnp.int32) - bias
    m = jax.lax.bitcast_convert_type((bits & ity((1 << nm) - 1)) | ity(bias << nm), y.dtype)
    t = m - 1.0
    return e.astype(y.dtype) + t * (_C0 + (1.0 - _C0) * t)


def _tau_inverse(s, xp=jnp):
    """`|r|` with `tau(|r|) = s` (`s >= 0`): `2^e (1 + t) - 1`, `e = floor(s)`, `L(t) = s - e`
    (the root of a quadratic, in its form without cancellation)."""
    e = xp.floor(s)
    f = s - e
    t = 2.0 * f / (_C0 + xp.sqrt(_C0 * _C0 + 4.0 * (1.0 - _C0) * f))
    return xp.exp2(e) * (1.0 + t) - 1.0


def _piece_ends(s_top, pieces, xp=jnp):
    """`(r_1, ..., r_P)`, `r_p = tau^-1(p s_T / P)`: the ends of the pieces (equal in
    `tau(|r|)`, `r_P = R_T`), and `(g_p, h_p)`, `p = 1..P-1`, of the Moebius map
    `x = h_p (|r| - g_p)/(|r| + g_p)` of piece `p` onto `[-1, 1]`: `g_p = sqrt(r_p r_{p+1})`,
    `h_p = (sqrt(r_{p+1}) + sqrt(r_p))/(sqrt(r_{p+1}) - sqrt(r_p))`. A function of `log |r|` on
    a piece of ratio `rho = r_{p+1}/r_p` then converges like a series in `x` with its
    singularities (`r = 0` and `r = inf`) at `x = +-h_p`, about twice as large a Bernstein
    ellipse parameter as with an affine map, and `x` costs a division where `s` costs an
    `asinh`.
    `xp`: `jax.numpy`, or `numpy` for the exporters (float64 whatever JAX's x64 setting)."""
    p = xp.arange(1, pieces + 1, dtype=s_top.dtype)
    ends = _tau_inverse(p * (s_top / pieces), xp)
    sq = xp.sqrt(ends)
    g = sq[:-1] * sq[1:]
    h = (sq[1:] + sq[:-1]) / (sq[1:] - sq[:-1])
    return ends, g, h


def _piece_index(ra, s_top, pieces):
    """The piece of each `ra = |r|`: `floor(tau(|r|) P / s_T)` in `[0, P]` (`P`: the tail), a
    few operations whatever `P` (the same piece as comparing `|r|` with the ends `r_p`, but
    for points within rounding of an end, where both pieces' series agree)."""
    v = (_tau(ra) * (pieces / s_top)).astype(jnp.int32)  # tau >= 0 and finite: a floor
    return jnp.minimum(v, pieces)


def _pick(table, idx):
    """`table[idx]` per point: the piece's entry of a small table (`(pieces + 1,)`), a gather
    that XLA fuses into the elementwise loop (`idx` is in range by construction)."""
    return jnp.take(table, idx, mode="clip")


def _maps(a, s_top, pieces):
    """`(D, H, K)`, `(P + 1,)` each: the local variable of row `p` is `x = H_p + K_p d`,
    `d = 1/(|r| + D_p)`. Pieces `1..P-1`: the Moebius map `h (|r| - g)/(|r| + g)`
    (`D = g`, `H = h`, `K = -2 h g`); the tail: `x = 1 - 2 q / Q_TAIL` with
    `q = 1/(1 + |r|/a) = a d` (`D = a`, `H = 1`, `K = -2 a / Q_TAIL`), so one division per
    point serves both and `r = inf` gives `d = 0`, `x = 1`, `q = 0` without `inf/inf`. Row 0
    (the first piece, a series in `(r/r_1)^2`) holds finite stand-ins."""
    _, g, h = _piece_ends(s_top, pieces)
    one = jnp.ones((1,), g.dtype)
    D = jnp.concatenate([one, g, a[None]])
    H = jnp.concatenate([one, h, one])
    K = jnp.concatenate([0.0 * one, -2.0 * h * g, (-2.0 / Q_TAIL) * a[None]])
    return D, H, K


def _materialise(table):
    """`table`, computed once: a product with the identity, which XLA does not fuse into the
    elementwise loop (a table fused into a gather is recomputed at every point: its divisions
    and square roots made the lookup 10x slower than the series)."""
    return table @ jnp.eye(table.shape[-1], dtype=table.dtype)


def _locate(ra, a, s_top, pieces):
    """`(x, idx, inner, first, d, q)` at `ra = |r|`: the local Chebyshev variable of each
    point's piece, the piece's index (`P` for the tail; by arithmetic, `_piece_index`),
    whether it is an inner piece (`|r| < R_T`) or the first one, `d = 1/(|r| + D_p)` of its
    map (`_maps`) and the tail's `q` (1 in the pieces)."""
    P = pieces
    D, H, K = _materialise(jnp.stack(_maps(a, s_top, P)))
    r1 = _piece_ends(s_top, P)[0][0]
    idx = _piece_index(ra, s_top, P)  # r = inf and NaN: the tail (NaN propagates through d)
    inner = idx < P
    first = idx == 0
    d = 1.0 / (ra + _pick(D, idx))
    x = _pick(H, idx) + _pick(K, idx) * d
    # the first piece in (r/r_1)^2: phi' is even in r, so d phi'/dr = 0 at r = 0
    c = 2.0 / (r1 * r1)
    x = jnp.where(first, c * (ra * ra) - 1.0, x)
    q = jnp.where(inner, 1.0, a * d)  # 0 at r = inf
    return x, idx, inner, first, d, q


@functools.cache
def _power_basis(n):
    """`M`, `N x N`: row `j` holds the coefficients of `T_j(x)` in powers of `x`, so that
    `c @ M` are those of `sum_j c_j T_j`."""
    from numpy.polynomial import chebyshev as C

    M = np.zeros((n, n))
    for j in range(n):
        p = C.cheb2poly(np.eye(n)[j])
        M[j, : p.size] = p
    return M


def _horner(coef, x, idx):
    """`sum_j c_j T_j(x)` with the coefficients of the point's piece (row `idx` of `coef`), by
    Horner's rule in powers of `x` (`N - 1` multiply-adds, against `2 (N - 1)` operations for
    Clenshaw; the series converge fast, `|c_j| 2^j` falls with `j`, so the power form loses no
    accuracy the certificate would see: the certified evaluator is this one)."""
    n = coef.shape[-1]
    t = _materialise(coef @ jnp.asarray(_power_basis(n), coef.dtype))
    acc = _pick(t[:, n - 1], idx)
    for j in range(n - 2, -1, -1):
        acc = acc * x + _pick(t[:, j], idx)
    return acc


def _series(coef, ra, a, s_top, pieces):
    """`phi'` at `ra = |r|` from the piecewise series `coef` (`(pieces + 1, N)`)."""
    x, idx, _, _, _, q = _locate(ra, a, s_top, pieces)
    return _horner(coef, x, idx) * q


@functools.cache
def _derivative_maps(n):
    """`(D, H)`, `N x N`: `c @ D` are the coefficients of `dS/dx`, `c @ H` those of
    `(1 - x) dS/dx - S` (the tail: `d(S q)/d rho = q^2 ((1 - x) S' - S)` with
    `x = 1 - 2 q / q_T`, `dq/d rho = -q^2`). Both are polynomials of degree `< N`."""
    from numpy.polynomial import chebyshev as C

    D = np.zeros((n, n))
    H = np.zeros((n, n))
    for m in range(n):
        g = np.zeros(n)
        g[m] = 1.0
        dg = C.chebder(g) if m > 0 else np.zeros(1)
        D[m, : dg.size] = dg
        h = C.chebsub(C.chebmul([1.0, -1.0], dg), g)
        H[m, : min(n, h.size)] = h[:n]
    return D, H


def _derivative_coef(coef, pieces):
    """Coefficients of `dS/dx` (inner pieces) and of `d phi'/d rho / q^2` (the tail)."""
    D, H = (jnp.asarray(m, coef.dtype) for m in _derivative_maps(coef.shape[-1]))
    return jnp.concatenate([coef[:pieces] @ D, coef[pieces:] @ H], axis=0)


def _slope(coef, ra, a, s_top, pieces):
    """`d phi'/d|r|` alone: one series whose rows carry the piece's factor of `dx/d|r|`
    (`4/r_1^2` times `|r|` in the first piece, `-K` times `d^2` in the others, `a d^2` in
    the tail: `d phi'/d rho = q^2 Sd`, `rho = |r|/a`, `q = a d`), so the loop is the value's
    with one more product."""
    x, idx, _, first, d, _ = _locate(ra, a, s_top, pieces)
    r1 = _piece_ends(s_top, pieces)[0][0]
    K = _maps(a, s_top, pieces)[2]
    row = jnp.concatenate([(4.0 / (r1 * r1))[None], -K[1:pieces], a[None]])
    Sd = _horner(_derivative_coef(coef, pieces) * row[:, None], x, idx)
    return Sd * jnp.where(first, ra, d * d)


def _slopes(coef, ra, a, s_top, pieces, with_s=True):
    """`(d phi'/d|r|, d phi'/da, d phi'/ds_T)` at `ra`, from the derivative series."""
    x, idx, inner, first, d, q = _locate(ra, a, s_top, pieces)
    Sd = _horner(_derivative_coef(coef, pieces), x, idx)
    ends = _piece_ends(s_top, pieces)[0]
    fin = jnp.isfinite(ra)
    ra_f = jnp.where(fin, ra, 0.0)
    # dx/d|r|: 4 |r| / r_1^2 in the first piece, -K d^2 in the others (2 h g / (|r| + g)^2)
    K = _pick(_maps(a, s_top, pieces)[2], idx)
    dx = jnp.where(first, 4.0 * ra_f / (ends[0] * ends[0]), -K * d * d)
    # tail: d phi'/d rho = q^2 Sd, rho = |r|/a, q = a d
    d_ra = jnp.where(inner, Sd * dx, Sd * (a * d * d))
    d_a = jnp.where(inner | ~fin, 0.0, -Sd * (q * q) * (ra_f / a) / a)
    if not with_s:
        return d_ra, d_a, None
    # d x/d s_T through the pieces' ends (x at fixed |r|): r_1 in the first piece, (g, h) after
    _, g, h = _piece_ends(s_top, pieces)
    dends, dg, dh = jax.jvp(lambda s: _piece_ends(s, pieces), (s_top,), (jnp.ones_like(s_top),))[1]
    zero = jnp.zeros((1,), ra.dtype)
    one = jnp.ones((1,), ra.dtype)
    gp = _pick(jnp.concatenate([one, g, one]), idx)
    hp = _pick(jnp.concatenate([one, h, one]), idx)
    gd = _pick(jnp.concatenate([zero, dg, zero]), idx)
    hd = _pick(jnp.concatenate([zero, dh, zero]), idx)
    rm = jnp.where(inner & ~first, ra, 0.0)
    den = 1.0 / (rm + gp)
    u = jnp.where(first, ra, 0.0) / ends[0]
    dx_s0 = -4.0 * u * u * (dends[0] / ends[0])
    dx_sm = -2.0 * hp * rm * den * den * gd + (rm - gp) * den * hd
    d_s = jnp.where(inner, Sd * jnp.where(first, dx_s0, dx_sm), 0.0)
    return d_ra, d_a, d_s


def _apart(ra):
    """`ra` behind an optimisation barrier: the derivative series' loop stays apart from the
    value's (fused into one two-output loop, the gathers of both made value + derivative 2.6x
    the value's time instead of 1.6x, measured at 20 x 12)."""
    return jax.lax.optimization_barrier(ra)


def _abs_and_sign(r):
    """`(|r|, s)` with `|r| = s r` and `s = +-1`, never 0: then `d|r|/dr = 1` at `r = 0`, and
    the curvature there of the even `phi'(|r|)` is `phi''(0)`, not 0 (`s^2 = 1`)."""
    s = jnp.where(r < 0, -1.0, 1.0).astype(r.dtype)
    return r * s, s


def _apply_value(coef, a, s_top, r, pieces):
    return _series(coef, jnp.abs(r), a, s_top, pieces)


_apply = jax.custom_jvp(_apply_value, nondiff_argnums=(4,))


def _apply_jvp(pieces, primals, tangents):
    # The value and the derivative are two series of their own (XLA splits a two-output
    # elementwise loop into two loops that would each recompute a shared recurrence).
    coef, a, s_top, r = primals
    dcoef, da, ds_top, dr = tangents
    ra, sign = _abs_and_sign(r)
    phi = _series(coef, ra, a, s_top, pieces)
    out = jnp.zeros_like(phi)
    if _is_zero(da) and _is_zero(ds_top) and not _is_zero(dr):
        out = _slope(coef, _apart(ra), a, s_top, pieces) * sign * dr
    elif not (_is_zero(da) and _is_zero(ds_top) and _is_zero(dr)):
        d_ra, d_a, d_s = _slopes(coef, _apart(ra), a, s_top, pieces, not _is_zero(ds_top))
        if not _is_zero(dr):
            out = out + d_ra * sign * dr
        if not _is_zero(da):
            out = out + d_a * da
        if not _is_zero(ds_top):
            out = out + d_s * ds_top
    if not _is_zero(dcoef):
        out = out + _series(dcoef, ra, a, s_top, pieces)  # linear in the coefficients
    return phi, out


_apply.defjvp(_apply_jvp, symbolic_zeros=True)


# One compiled program per shape and dtype (eagerly, the ~300 operations would be dispatched one
# by one); inside a user's jit it is inlined.
def _apply_gain(coef, gain, a, s_top, r, pieces):
    """`gain` times the series (one program with it: the same rounding under a user's `jit`)."""
    return gain * _apply(coef, a, s_top, r, pieces)


_apply_jit = jax.jit(_apply_gain, static_argnums=(5,))


@functools.partial(jax.jit, static_argnums=(4,))
def _value_and_derivative(coef, a, s_top, r, pieces):
    ra, sign = _abs_and_sign(r)
    phi = _series(coef, ra, a, s_top, pieces)
    return phi, _slope(coef, _apart(ra), a, s_top, pieces) * sign


def _solver_value_and_slope(coef, a, s_top, r, pieces, slope=True):
    """`(phi', d phi'/dr)` in one pass for a solver's wall (a few points): one piece lookup,
    one gather of the piece's value and derivative coefficients, and both series as
    `sum_j c_j cos(j theta)`, `theta = arccos x` (rounding `~N^2 eps`, against `N eps` for
    Clenshaw: far below the `rtol` a model is built for). The program is a few dozen
    operations whatever `N` and `P`; for many points the module's evaluator (Clenshaw, fused)
    is the faster one."""
    P = pieces
    ra, sign = _abs_and_sign(r)
    x, idx, inner, first, d, q = _locate(ra, a, s_top, P)
    n = coef.shape[-1]
    cos = jnp.cos(jnp.arccos(jnp.clip(x, -1.0, 1.0))[..., None] * jnp.arange(n, dtype=ra.dtype))
    if not slope:
        S = jnp.sum(jnp.take(coef, idx, axis=0, mode="clip") * cos, axis=-1)
        return S * q, None
    table = jnp.stack([coef, _derivative_coef(coef, P)], axis=1)  # (P + 1, 2, N)
    S = jnp.sum(jnp.take(table, idx, axis=0, mode="clip") * cos[..., None, :], axis=-1)
    S, Sd = S[..., 0], S[..., 1]
    # dx/d|r|: 4 |r| / r_1^2 in the first piece, -K d^2 in the others; the tail
    # d phi'/d rho = q^2 Sd, rho = |r|/a, q = a d
    r1 = _piece_ends(s_top, P)[0][0]
    K = _pick(_maps(a, s_top, P)[2], idx)
    dx = jnp.where(first, 4.0 * jnp.where(first, ra, 0.0) / (r1 * r1), -K * d * d)
    phi = S * q
    d_ra = jnp.where(inner, Sd * dx, Sd * (a * d * d))
    return phi, d_ra * sign


# --------------------------------------------------------------------------------------------
# The model


def _short_repr(law) -> str:
    """`RigidBody(mu=0.3, e_w=0.9)`: a law with its scalar parameters as numbers (arrays by
    shape, traced ones as such); a law that is no dataclass by its own `repr`."""
    if not dataclasses.is_dataclass(law):
        return repr(law)
    parts = []
    for f in dataclasses.fields(law):
        v = getattr(law, f.name)
        if not is_concrete(v):
            s = "traced"
        elif isinstance(v, (str, bool)) or v is None:
            s = repr(v)
        elif np.ndim(v) == 0 and np.asarray(v).dtype.kind in "iuf":
            s = repr(np.asarray(v).item())
        elif np.ndim(v):
            s = f"array{np.shape(v)}"
        else:
            s = repr(v)
        parts.append(f"{f.name}={s}")
    return f"{type(law).__name__}({', '.join(parts)})"


def _float_r(r):
    r = jnp.asarray(r)
    if not jnp.issubdtype(r.dtype, jnp.floating):
        r = r.astype(jnp.result_type(float))
    return r


@pytree(meta=("pieces", "terms", "kinematics", "rtol", "method"))
class WallModel(Method):
    """`phi'(r)` of one wall (fixed law and kinematics), a piecewise Chebyshev series.

    Build with `wall_model`. Calling `model(r)` (or `model.phi(r)`) evaluates `phi'`
    elementwise (broadcasting, even in `r`, `r = +-inf` gives 0, NaN propagates) in the floating
    dtype of `r`; it is jit-able, vmap-able and differentiable: in `r` by a `custom_jvp` (the
    derivative series, finite for every `r` including 0, the largest float and `+-inf`), and
    in the coefficients, hence in the law's parameters (`mu`, `e_w`, `nu`, ...) through a
    traced build (`jax.grad(lambda mu: wall_model(RigidBody(mu, e))(r))`).

    A wall model is also a method (`Method`) for its own wall, with the call signature of
    every method: `model(r, k, law=..., kinematics=...)` is
    `effective_specularity(r, k, law=..., method=model)` (the law defaults to the model's
    own), and `specularity(u, theta, law=model.law, method=model)` and
    `couette.Wall(mu, e_w, law=..., method=model)` use it; a different law, `k` or
    kinematics raises `ValueError` (NaN under `jit` for a different `k`). `model(r)` alone
    is :meth:`phi`, the model's own fast evaluation.

    Wall models compare and hash by value (`jaxbc._src.pytree.value_key`): equal when their
    law, kinematics, `rtol`, sizes, coefficients and certified error are (bit for bit), so a
    pickled model equals its original and a concrete model can be a static argument of
    `jax.jit`. A model with traced leaves raises `TypeError` when compared or hashed.

    Parameters
    ----------
    coef : jax.Array
        `(pieces + 1, terms)` Chebyshev coefficients: of `phi'` on each of the `pieces` pieces
        of `[0, R_T]` (equal in `tau(|r|)`; in the local variable of the module
        notes), and (last row) of `phi'/q` in the tail; for `k < K_LINEAR` those of the wall
        at `k = K_LINEAR`.
    gain : jax.Array
        The model is `gain` times the series: `k / max(k, K_LINEAR)`, 1 for every wall with
        `k >= K_LINEAR = 1e-10` (`phi'` is linear in `k` below, docs/model.md).
    scale : jax.Array
        `a`: `q = 1/(1 + |r|/a)` in the tail.
    s_top : jax.Array
        `tau(R_T)`, where the tail begins; the pieces' ends are `tau^-1(p s_top / pieces)`
        (`tau`, a stand-in for `log2(1 + |r|)`: the module notes).
    max_rel_error : jax.Array
        The certified error of this wall model, a bound on its relative error against the true
        `phi'`: the largest deviation from the accurate method found when built (see the
        module notes on certification) plus the accurate method's own error bound
        (`REFERENCE_ERRORS`). NaN when built under a transformation, where it cannot be
        certified.
    law : pytree
        The collision law the model was built for (its leaves are leaves of the model).
    pieces : int
        Pieces of `[0, R_T]` (static, from `rtol` alone, `SIZES`); the tail `|r| >= R_T` is
        one more series, so the model has `pieces + 1` series (the rows of `coef`): 20 + 1
        at the default `rtol` of float64.
    terms : int
        Chebyshev terms of each series (static, from `rtol` alone).
    kinematics : str
        `"planar"` or `"full"`.
    rtol : float
        The tolerance asked for.
    method : str
        The accurate method it was built from and certified against (`"exact"` or
        `"quadrature(nodes=n)"`).

    Raises
    ------
    ValueError
        Used as a method for another wall (law kind, parameters or kinematics).
    """

    name: ClassVar[str] = "wall_model"
    laws: ClassVar[tuple[str, ...]] = ("rigid", "wu", "user")
    instead: ClassVar[str] = "a wall model built for this wall"

    coef: jax.Array
    gain: jax.Array
    scale: jax.Array
    s_top: jax.Array
    max_rel_error: jax.Array
    law: object
    pieces: int
    terms: int
    kinematics: str
    rtol: float
    method: str

    def __repr__(self) -> str:
        # short: the wall and the model's sizes and certificate, not the coefficient array
        err = self.max_rel_error
        err_s = f"{float(np.asarray(err)):.2g}" if is_concrete(err) else "traced"
        return (
            f"WallModel(law={_short_repr(self.law)}, kinematics={self.kinematics!r}, "
            f"rtol={self.rtol:g}, pieces={self.pieces} (+ tail), terms={self.terms}, "
            f"method={self.method!r}, max_rel_error={err_s})"
        )

    @in_float32(follow=("r",))
    def phi(self, r):
        """`phi'(r)` of this wall: the model's own evaluation (no argument checks), elementwise
        in the floating dtype of `r`; differentiable in `r` and in the coefficients."""
        r = _float_r(r)
        dt = r.dtype
        return _apply_jit(
            self.coef.astype(dt),
            self.gain.astype(dt),
            self.scale.astype(dt),
            self.s_top.astype(dt),
            r,
            self.pieces,
        )

    def default_law(self):
        """The law the model was built for."""
        return self.law

    def __call__(self, r, k=None, *, law=None, kinematics=None):
        """`model(r)` is :meth:`phi`; with `k`, `law` or `kinematics` it is the method's call
        of every method, `effective_specularity(r, k, law=..., method=model)` (a law or `k`
        not the model's own wall raises `ValueError`)."""
        if k is None and law is None and kinematics in (None, self.kinematics):
            return self.phi(r)
        return Method.__call__(self, r, k, law=law, kinematics=kinematics)

    def supports(self, law_kind_: str, kinematics: str) -> bool:
        """Only its own law kind and kinematics."""
        return law_kind_ == law_kind(self.law) and kinematics == self.kinematics

    def own_kinematics(self) -> str:
        """The kinematics the model was built with."""
        return self.kinematics

    def check_wall(self, k, law, by_name: bool) -> None:
        """Raise `ValueError` if a concrete `law` (or `k`) is not the wall's own.

        A law given by name carries only its shape (`nu`): then `k` is compared.
        """
        if type(law) is not type(self.law):
            raise ValueError(
                f"this wall model was built for {_short_repr(self.law)}; it cannot evaluate "
                f"{_short_repr(law)}."
            )
        if by_name:
            law = dataclasses.replace(law, mu=self.law.mu, e_w=self.law.e_w)
            if disagreement(k, _k(self.law)) is True:  # equal to rounding: accepted
                raise ValueError(
                    f"k conflicts with this wall model, built for k = {float(_k(self.law)):.6g} "
                    f"({_short_repr(self.law)}); build one for that wall with "
                    "jaxbc.wall_model(...)."
                )
        mine = jax.tree_util.tree_leaves(self.law)
        theirs = jax.tree_util.tree_leaves(law)
        pairs = list(zip(mine, theirs, strict=True))
        if all(is_concrete(a) and is_concrete(b) for a, b in pairs) and not all(
            np.array_equal(np.asarray(a), np.asarray(b)) for a, b in pairs
        ):
            raise ValueError(
                f"this wall model was built for {_short_repr(self.law)}, not {_short_repr(law)}: "
                "build one for that wall with jaxbc.wall_model(law, kinematics=...)."
            )

    def evaluate(self, r, k, law, kinematics):
        """`self(r)`; NaN where `k` is not this wall's (a traced law cannot be compared)."""
        k_self = jnp.asarray(_k(self.law), r.dtype)
        return nan_where(differs(k, k_self), self.phi(r))

    def partials(self, r, k, law, kinematics, with_r=True, with_k=False):
        """`(phi', d phi'/dr, d phi'/dk)` in one pass (one piece lookup, both series); NaN
        where `k` is not this wall's, as :meth:`evaluate`. `phi'` does not depend on `k`
        otherwise (a model is built for one wall): `d phi'/dk = 0`."""
        dt = r.dtype
        phi, dr = _solver_value_and_slope(
            self.coef.astype(dt), self.scale.astype(dt), self.s_top.astype(dt), r, self.pieces,
            with_r,
        )  # fmt: skip
        gain = self.gain.astype(dt)
        phi = nan_where(differs(k, jnp.asarray(_k(self.law), dt)), gain * phi)
        dr = None if dr is None else gain * dr
        return phi, dr, (jnp.zeros_like(phi) if with_k else None)

    @in_float32(follow=("r",))
    def value_and_derivative(self, r):
        """`(phi', d phi'/dr)` in one pass."""
        r = _float_r(r)
        dt = r.dtype
        gain = self.gain.astype(dt)
        phi, d = _value_and_derivative(
            self.coef.astype(dt), self.scale.astype(dt), self.s_top.astype(dt), r, self.pieces
        )
        return gain * phi, gain * d


def _cheb_nodes(n):
    return np.cos(np.pi * (np.arange(n) + 0.5) / n)  # x_j, descending


@functools.cache
def _dct_matrix(n):
    """`c = T g`: Chebyshev coefficients from values at the first-kind points."""
    j = np.arange(n) + 0.5
    m = np.arange(n)[:, None]
    T = (2.0 / n) * np.cos(np.pi * m * j[None, :] / n)
    T[0] *= 0.5
    return T


def _points(x, pieces, a, s_top, dtype):
    """`r >= 0` at the local variables `x` (`(n,)`) of every piece, `(pieces + 1, n)`, and
    `q` of the tail row (computed without cancellation: `q = q_T (1 - x)/2`)."""
    xs = jnp.asarray(x, dtype)
    ends, g, h = _piece_ends(jnp.asarray(s_top, dtype), pieces)
    r0 = ends[0] * jnp.sqrt(0.5 * (xs + 1.0))[None, :]  # x = 2 (r/r_1)^2 - 1
    # x = h (r - g)/(r + g): r = g (h + x)/(h - x), h > 1 >= |x|
    rm = g[:, None] * (h[:, None] + xs) / (h[:, None] - xs)
    qt = Q_TAIL * 0.5 * (1.0 - xs)
    r_tail = a * ((1.0 - qt) / qt)  # qt > 0 at the points used
    return jnp.concatenate([r0, rm, r_tail[None, :]], axis=0), qt


def _sampling_margin(n):
    """`1 / cos(N d/2)`, `d = pi/(m N - 1)` the check grid's step in `theta = arccos x`.

    The interpolation error of `N` Chebyshev terms is, to leading order, `A cos(N theta + c)`;
    every point of a piece lies within `d/2` of a check point, so the largest error sampled is
    at least `cos(N d/2)` (0.92 for `m = 4`) of the largest error. The certificate is the
    sampled maximum times this margin: a bound, not an estimate that may fall short.
    """
    m = _CHECK_DENSITY * n
    return 1.0 / math.cos(math.pi * n / (2.0 * (m - 1)))


def _check_x(n):
    m = _CHECK_DENSITY * n
    return np.cos(np.pi * np.arange(m) / (m - 1))  # equal steps in theta = arccos x, x = 1..-1


def _build_impl(law, kinematics, pieces, n, certify):
    dtype = jnp.result_type(*jax.tree_util.tree_leaves(law), float)
    a, s_top = _geometry(law, dtype)
    r_nodes, q_nodes = _points(_cheb_nodes(n), pieces, a, s_top, dtype)
    if certify:
        xc = _check_x(n)[1:]  # the tail row: without x = 1 (q = 0, r = inf)
        r_check, _ = _points(xc, pieces, a, s_top, dtype)
        far = Q_TAIL * 10.0 ** -np.arange(1.0, _TAIL_DECADES[_kind(law, kinematics)] + 1)
        r_far = a * jnp.asarray((1.0 - far) / far, dtype)
        r_check = jnp.concatenate([r_check.ravel(), r_far, jnp.zeros((1,), dtype)])
        r_all = jnp.concatenate([r_nodes.ravel(), r_check])
    else:
        r_all = r_nodes.ravel()
    k_b, gain = _built_k(law, dtype)
    vals = _accurate(law, kinematics, r_all, k_b)
    g = vals[: r_nodes.size].reshape(r_nodes.shape)
    g = g.at[pieces].divide(q_nodes)
    coef = g @ jnp.asarray(_dct_matrix(n).T, dtype)
    k = jnp.asarray(_k(law), dtype)
    coef = nan_where(~((k >= 0) & (k <= K_MAX)), coef)  # outside: NaN, never plausible
    if certify:
        return coef, gain, a, s_top, r_check, vals[r_nodes.size :]
    return coef, gain, a, s_top, None, None


def _certify(coef, a, s_top, r_check, ref, pieces):
    """Largest relative deviation of the series, evaluated as a user evaluates it (the compiled
    evaluator; the gain is one exact or correctly rounded product), from the accurate method's
    values `ref` at `r_check`, times the sampling margin. The accurate method's own error is
    added by the caller. `k = 0` is built as `k = K_LINEAR` with the gain 0: exactly 0."""
    got = _apply_jit(coef, jnp.ones((), coef.dtype), a, s_top, r_check, pieces)
    margin = _sampling_margin(coef.shape[-1])
    if all(is_concrete(v) for v in (got, ref)):  # NumPy: no eager JAX operations to compile
        got, ref = np.asarray(got), np.asarray(ref)
        if not np.all(np.isfinite(ref)):
            return np.asarray(np.nan, ref.dtype)
        tiny = np.finfo(ref.dtype).tiny
        return np.max(np.abs(got - ref) / np.maximum(np.abs(ref), tiny)) * margin
    tiny = jnp.finfo(ref.dtype).tiny
    err = jnp.max(jnp.abs(got - ref) / jnp.maximum(jnp.abs(ref), tiny)) * margin
    return nan_where(~jnp.all(jnp.isfinite(ref)), err)


_build = jax.jit(_build_impl, static_argnums=(1, 2, 3, 4))


def _floor(law, kinematics, dtype):
    if jnp.finfo(dtype).bits < 64:
        return _FLOOR_FLOAT32
    return FLOORS[_kind(law, kinematics)]


def default_rtol(dtype) -> float:
    """`DEFAULT_RTOL` for a law of floating `dtype`: 1e-10 in float64, 1e-5 in float32."""
    return DEFAULT_RTOL["float32" if jnp.finfo(dtype).bits < 64 else "float64"]


def _sizes(rtol):
    for lim, p, n in SIZES:
        if rtol >= lim:
            return p, n
    return SIZES[-1][1:]  # pragma: no cover - the last entry has lim 0


def _check_k(law):
    """`ValueError` for a concrete `k` outside `[0, K_MAX]` (or not finite)."""
    k = _k(law)
    if is_concrete(k):
        kv = np.asarray(k)
        if not (np.all(np.isfinite(kv)) and np.all(kv >= 0) and np.all(kv <= K_MAX)):
            raise ValueError(
                f"k = (7/2) mu (1 + e_w) = {float(np.ravel(kv)[0])!r} of law {_short_repr(law)} is "
                f"outside [0, {K_MAX:g}], the walls a wall model is built for; use "
                "effective_specularity with the exact method or quadrature for such a wall."
            )


@in_float32(follow=())
def wall_model(law, *, kinematics="planar", rtol=None, certify=None) -> WallModel:
    """Build the wall model `phi'(r)` of one wall: `law` and `kinematics` fixed.

    Parameters
    ----------
    law : collision law pytree
        `RigidBody`, `WuEtAl` or a user law (a pytree with
        `mu`, `e_w` and `g(psi)`; `psi_breaks` and `psi_sat` are used if present), with
        `k = (7/2) mu (1 + e_w)` in `[0, 1e4]` (`k = 0`, a frictionless wall, gives the exact
        zero). Its parameters may be traced: the build is a JAX computation, differentiable in
        them.
    kinematics : {"planar", "full"}
        As for `effective_specularity`.
    rtol : float, optional
        Relative tolerance (static), down to the floor a model can certify
        (`FLOORS`; 5e-6 for a float32 law). Default (`None`): `DEFAULT_RTOL` for the law's
        floating dtype (its leaves' result type with JAX's default float: float32 unless x64
        is enabled), 1e-10 in float64 and 1e-5 in float32. The sizes
        come from `rtol` alone (`SIZES`): every wall
        built for one `rtol` (and law type, kinematics, dtype) shares one compiled build and
        one compiled evaluator.
    certify : bool, optional
        Compare with the accurate method on the check grid; `max_rel_error` is the sampled
        error (with its sampling margin) plus the accurate method's own error bound
        (`REFERENCE_ERRORS`, measured against mpmath): a bound on the error against the true
        `phi'`, not against the accurate method alone. Default: when
        the law's parameters are concrete. Under a transformation the check costs ten times
        the build and cannot act on its result; `max_rel_error` is then NaN.

    Returns
    -------
    WallModel

    Raises
    ------
    ValueError
        For `rtol <= 0` or not a number, an unknown `kinematics`, `rtol` below what the
        accurate method can certify (the message states that floor), a concrete `k` outside
        `[0, 1e4]` (NaN coefficients when traced), or a concrete certified build whose error
        exceeds `rtol`.
    """
    check_kinematics(kinematics)
    if not callable(getattr(law, "g", None)) or getattr(law, "mu", None) is None:
        raise ValueError(f"law {law!r} is not a collision law (needs mu, e_w and g(psi)).")
    leaves = jax.tree_util.tree_leaves(law)
    dtype = jnp.result_type(*leaves, float)
    if rtol is None:
        rtol = default_rtol(dtype)
    if isinstance(rtol, bool) or not isinstance(rtol, (int, float, np.floating, np.integer)):
        raise ValueError(f"rtol must be a positive number (static); got {rtol!r}.")
    rtol = float(rtol)
    if not rtol > 0.0:
        raise ValueError(f"rtol must be > 0; got {rtol!r}.")
    floor = _floor(law, kinematics, dtype)
    kind = _kind(law, kinematics)
    method = "exact" if kind == "exact" else f"quadrature(nodes={METHOD_NODES[kinematics]})"
    if rtol < floor:
        raise ValueError(
            f"rtol={rtol:g} is below the floor {floor:g} that a wall model can certify "
            f"against the accurate method ({method}) for {jnp.dtype(dtype).name} law "
            f"{_law_name(law)!r} with {kinematics!r} kinematics."
        )
    _check_k(law)
    concrete = all(is_concrete(x) for x in leaves)
    if certify is None:
        certify = concrete
    pieces, n = _sizes(rtol)
    coef, gain, a, s_top, r_check, ref = _build(law, kinematics, pieces, n, bool(certify))
    if certify:
        # a bound on the true error: the sampled one plus the accurate method's own (issue 24)
        ref_err = reference_error(kind, kinematics, coef.dtype)
        err = _certify(coef, a, s_top, r_check, ref, pieces) + ref_err
        err = jnp.where(gain == 0, 0.0, err)  # k = 0: the exact zero, the true phi'
    else:
        err = jnp.asarray(jnp.nan, coef.dtype)
    if certify and concrete:
        e = float(err)
        if not e <= rtol:
            raise ValueError(
                f"the wall model for law {_law_name(law)!r} ({kinematics!r} kinematics, "
                f"k = {float(_k(law)):.6g}) reaches only {e:.3g} relative error with {pieces} "
                f"pieces of {n} terms against the truth ({method}, itself within "
                f"{ref_err:.2g}); rtol={rtol:g}."
            )
    return WallModel(
        coef=coef,
        gain=gain,
        scale=a,
        s_top=s_top,
        max_rel_error=jnp.asarray(err),
        law=law,
        pieces=pieces,
        terms=n,
        kinematics=kinematics,
        rtol=rtol,
        method=method,
    )
