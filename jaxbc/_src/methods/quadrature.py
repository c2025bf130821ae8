r"""Effective specularity coefficient by quadrature, any collision law (Eq. 35–41, docs/model.md).

With `t = C_x / sqrt(Theta)` and `v = sqrt(3) r` (docs/model.md),

.. math::

    \phi'(r, k) = \frac{2}{7}\,\frac1v \int_0^\infty N(t)\, M(v, k t)\, dt,

where the inner mean `M(v, a)` over the tangential velocity `w` of the impacting particles is

* planar (the paper's step in Eq. 40): `M = E[a g(7|w|/a) sign(w)]`, `w ~ N(v, 1)`;
* full kinematics: `M = E[a g(7|w|/a) w_1/|w|]`, `w ~ N((v, 0), I_2)`, in polar form
  `M = int_0^inf a g(7 rho/a) rho exp(-(rho^2 + v^2)/2) I_1(rho v) d rho`.

`g = f/mu` is the law's impulse ratio (Eq. 21; `min(psi/7, 1)` for the rigid body, Eq. 15–19).

**Outer integral.** `M(v, k t)` changes only for `k t` in `[v - L, v + L] * 7/psi_sat`
(`psi_sat` the angle beyond which `g = 1`, `L` a few standard deviations of `w`): below,
every collision slides and `M = a E[sign w]` (resp. `a E[w_1/|w|]`); above, no collision
reaches `psi_sat` and `M` is a polynomial in `1/a`. Both outer pieces are integrated in
closed form (`int N(t) t`, `Q`, `E_1`) and only the window in between needs nodes. For
`k < 1` the window is wider than the Gaussian and a half-range Gauss–Hermite rule (weight
`exp(-t^2/2)` on `[0, inf)`, shifted to the window's start) is used; for `k >= 1` the
integrand changes over a width `~ 1/k` near `t = v/k` and a Gauss–Legendre rule on the window
is used instead. The choice is made per point, with the same node count. User laws without a
known `psi_sat` get the window `[0, 7 (v + L) / (psi_ref k)]` and a half-range Gauss–Hermite
rule on the rest.

**Inner mean.** Rigid body and Wu et al. (piecewise polynomial `g`), planar: truncated Gaussian
moments, in closed form. The rigid body's closed form cancels where `a` or `v` is small (its
terms are `O(1)`, `M ~ min(a, 1) min(v, 1)`); Taylor series in `v` and, in float32, in `a`
replace it there (`_rigid_planar_mean`). Other laws, and the full kinematics: Gauss–Legendre over
the window `|w| in [v - L, v + L]` split at the law's kinks `|w| = a psi_b / 7`, on the odd
part `int_0^inf a g(7x/a) [N(x - v) - N(x + v)] dx` (planar) or the Bessel form above (full).

**float32** follows float64 to ~1e-6 relative in value on the dense grid of
`benchmarks/float32_accuracy.py`. The partials follow to ~1e-6 of `phi/r` and `phi/k`
except (1) in the full kinematics at large `r` and `k`: there `M(v, a)` is
differentiated along `a ~ v` (the window moves with `v`), where its two partials cancel to
`~1/v`: an error `~ eps v` (1e-3 of `d ln phi'/d ln r` at `r = k = 1000`); (2) for
`v` just above the float32 window half-width `L = 5` (`r ~ 2.9`) at small `k`, where the
window's start `t_lo = (v - L)/k` begins to move, at the rate `1/k` (up to 9e-4 of
`d ln phi'/d ln r` at `r = 2.89, k = 5.8e-4`; float64, with `L = 7.5`: 2e-12). The
error follows that split if it is moved (to `v = 7.5`: 2e-3 at `r = 4.33`); not resolved.

**r = 0** and small `v`: where the closed forms would cancel (`M(v)/v` as a quotient loses
`eps/v`, its second derivative `3 eps/v^2`) the inner mean is its Taylor series in `v` (rigid
body below `v_rigid`; Wu et al. below `v_0 = 0.25`, in moments of `N` over `[0, b]` and beyond,
no division by `v`); every branch is guarded (double `where`) so gradients stay finite.

The node tables are `jaxbc/data/halfrange_gh.json` (made by
`scripts/make_halfrange_rules.py` in `4n + 60`-digit arithmetic).
"""

from __future__ import annotations

import json
import math
from functools import partial
from importlib import resources
from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np
from jax.scipy.special import erfc, i0e, i1e

from jaxbc._src.collision import law_kind
from jaxbc._src.domain import is_concrete, nan_where
from jaxbc._src.methods.special import erf_over_x

__all__ = [
    "DEFAULT_NODES",
    "QUADRATURE_SIZES",
    "gauss_legendre",
    "halfrange_gauss_hermite",
]

_DATA = json.loads(resources.files("jaxbc").joinpath("data/halfrange_gh.json").read_text())
QUADRATURE_SIZES: tuple[int, ...] = tuple(_DATA["sizes"])
"""Node counts of the shipped half-range Gauss–Hermite rules, the values `nodes=` accepts.

Value: `(4, 6, 8, 10, 12, 16, 20, 24, 28, 32, 40, 48, 64)`."""
DEFAULT_NODES: dict[tuple[str, str], int] = {
    ("rigid", "planar"): 24,
    ("wu", "planar"): 24,
    ("user", "planar"): 24,
    ("rigid", "full"): 24,
    ("wu", "full"): 24,
    ("user", "full"): 24,
}
"""Default `nodes` per `(law, kinematics)`: the cheapest shipped count meeting the accuracy
targets (`benchmarks/speed_vs_error.py`).

Value:

    {('rigid', 'planar'): 24,
     ('wu', 'planar'): 24,
     ('user', 'planar'): 24,
     ('rigid', 'full'): 24,
     ('wu', 'full'): 24,
     ('user', 'full'): 24}
"""

_SQRT2 = math.sqrt(2.0)
_SQRT3 = math.sqrt(3.0)
_INV_SQRT_2PI = 1.0 / math.sqrt(2.0 * math.pi)
_CUT = 2.5  # the inner window is also split at max(v, _CUT)
_C_END = 0.25  # the windows end at sqrt(v^2 + _C_END^2) + L (even in v; ~v + L)


def check_nodes(n) -> int:
    """`n` as an int if it is a shipped rule size.

    Raises
    ------
    ValueError
        If `n` is not one of :data:`QUADRATURE_SIZES`.
    """
    if (
        isinstance(n, bool)
        or not isinstance(n, (int, np.integer))
        or int(n) not in QUADRATURE_SIZES
    ):
        raise ValueError(
            f"nodes={n!r} is not a shipped rule; available node counts: {list(QUADRATURE_SIZES)}."
        )
    return int(n)


def _inner_nodes(n: int) -> int:
    """Nodes per piece of the inner rule for `nodes = n`: the largest size <= 2n/3."""
    return max([m for m in QUADRATURE_SIZES if 3 * m <= 2 * n] or [QUADRATURE_SIZES[0]])


def halfrange_gauss_hermite(n: int) -> tuple[np.ndarray, np.ndarray]:
    """Half-range Gauss–Hermite rule: `sum w_i f(t_i) = int_0^inf exp(-t^2/2) f(t) dt`.

    Exact for polynomials of degree `< 2n`; float64 nodes and weights from
    `jaxbc/data/halfrange_gh.json`.

    Parameters
    ----------
    n : int
        Number of nodes, one of :data:`QUADRATURE_SIZES` (a Python or NumPy integer; not a
        `bool`, a float or an array).

    Returns
    -------
    nodes, weights : numpy.ndarray
        Two new `float64` arrays of shape `(n,)`: the nodes in `(0, inf)`, increasing,
        and the positive weights (summing to `sqrt(pi/2)`).

    Raises
    ------
    ValueError
        If `n` is not one of :data:`QUADRATURE_SIZES`.
    """
    rule = _DATA["halfrange_hermite"][str(check_nodes(n))]
    return np.array(rule["nodes"]), np.array(rule["weights"])


def gauss_legendre(n: int) -> tuple[np.ndarray, np.ndarray]:
    """Gauss–Legendre rule on `[-1, 1]` from the same table (`n` in `QUADRATURE_SIZES`).

    `sum w_i f(x_i) = int_{-1}^1 f(x) dx`, exact for polynomials of degree `< 2n`.

    Parameters
    ----------
    n : int
        Number of nodes, one of :data:`QUADRATURE_SIZES` (a Python or NumPy integer; not a
        `bool`, a float or an array).

    Returns
    -------
    nodes, weights : numpy.ndarray
        Two new `float64` arrays of shape `(n,)`: the nodes in `(-1, 1)`, increasing and
        symmetric about 0, and the positive weights (summing to 2).

    Raises
    ------
    ValueError
        If `n` is not one of :data:`QUADRATURE_SIZES`.
    """
    rule = _DATA["legendre"][str(check_nodes(n))]
    return np.array(rule["nodes"]), np.array(rule["weights"])


# --------------------------------------------------------------------------------------------
# Settings per dtype


def _settings(dtype):
    """Numerical settings for `dtype` (:class:`_Settings`)."""
    if jnp.finfo(dtype).bits >= 64:
        return _Settings(7.5, 9.0, 0.25, 1e9, 1e-3, 2, 0.1, 5, 1e-9, 1e27)
    return _Settings(5.0, 6.0, 0.25, 1e5, 0.5, 5, 0.5, 5, 1e-4, 1e14)


class _Settings(NamedTuple):
    """Per-dtype settings of the integrator.

    L: window half-width in units of the `w` spread; T_max: end of the Gaussian; v0: the
    small-`v` switch of the Wu et al. inner mean; v_max: beyond, `phi'` depends on `v / k`
    only (to `O(v_max^-2)` relative, below rounding), and `(v, k)` is evaluated as
    `(v_max, k v_max / v)`. Rigid planar inner mean (:func:`_rigid_planar_mean`): the series
    in `v` (`v_series` terms) below `v_rigid`, the series in `a` (`a_series` terms, none: off)
    below `a_rigid`, the closed form above both. k_lin: below, the all-sliding
    `phi' = (2/7) k E[s]/(sqrt(2 pi) v)` (relative error `~k^2`). k_max: a clamp of `k`
    (after the large-`v` scaling), beyond which `phi'` is constant to rounding.
    """

    L: float
    T_max: float
    v0: float
    v_max: float
    v_rigid: float
    v_series: int
    a_rigid: float
    a_series: int
    k_lin: float
    k_max: float


def _N(x):
    return _INV_SQRT_2PI * jnp.exp(-0.5 * x * x)


def _Phi(x):
    return 0.5 * erfc(-x / _SQRT2)


def _Q(x):
    return 0.5 * erfc(x / _SQRT2)


@partial(jax.custom_jvp, nondiff_argnums=(1,))
def _exp1(x, rolled=False):
    """Exponential integral `E_1(x)`, `x > 0`, to ~1e-13 relative (small, fast program).

    Series `-gamma - ln x - sum (-x)^n / (n n!)` for `x < 3`; continued fraction
    `e^-x / (x + 1 - 1/(x + 3 - 4/(x + 5 - ...)))` (30 levels) above. `rolled`: both loops
    as scans (the same operations; a small program for a solver's wall). The derivative is
    the exact `E_1' = -e^-x / x` (:func:`_exp1_jvp`), not the loops differentiated: a
    Hessian's program then holds them once, not four times.
    """
    small = x < 3.0
    xs = jnp.where(small, x, 1.0)
    xl = jnp.where(small, 3.0, x)

    def series_term(carry, n):
        term, acc = carry
        term = term * (-xs) / n
        return (term, acc + term / n), None

    def fraction_level(f, n):
        return xl + (2.0 * n - 1.0) - (n * n) / f, None

    carry = (jnp.ones_like(x), jnp.zeros_like(x))
    f = xl + 61.0
    if rolled:
        carry, _ = jax.lax.scan(series_term, carry, jnp.arange(1.0, 36.0, dtype=x.dtype))
        f, _ = jax.lax.scan(fraction_level, f, jnp.arange(30.0, 0.0, -1.0, dtype=x.dtype))
    else:
        for n in range(1, 36):
            carry, _ = series_term(carry, float(n))
        for n in range(30, 0, -1):
            f, _ = fraction_level(f, float(n))
    series = -0.5772156649015329 - jnp.log(xs) - carry[1]
    return jnp.where(small, series, jnp.exp(-xl) / f)


@_exp1.defjvp
def _exp1_jvp(rolled, primals, tangents):
    (x,), (dx,) = primals, tangents
    return _exp1(x, rolled), -jnp.exp(-x) / x * dx


@partial(jax.custom_jvp, nondiff_argnums=(2,))
def _k_at_v_max(k, ra, ra_max):
    """`k ra_max / ra`: the `k` that gives at `r = ra_max` the `phi'` of `(ra, k)`, `v > v_max`.

    Not `ra / ra_max` or `1 / ra` (v overflows at 1e308); the derivative is written as
    `(out / ra) dra`: autodiff's `k ra_max ra^-2` passes through values below the smallest
    normal float32 (flushed to 0: `d phi'/dr = 0` at `r = 1.4e15`, `k = 0.003`).
    """
    return k * (ra_max / ra)


@_k_at_v_max.defjvp
def _k_at_v_max_jvp(ra_max, primals, tangents):
    k, ra = primals
    dk, dra = tangents
    ratio = ra_max / ra
    out = k * ratio
    return out, ratio * dk - (out / ra) * dra


def _safe_div(x, y):
    """`x / y` with `y == 0` giving 0 (gradients finite)."""
    ok = y != 0
    return jnp.where(ok, x / jnp.where(ok, y, 1.0), 0.0)


# --------------------------------------------------------------------------------------------
# Laws


class _Law:
    """What the integrator needs to know about a law, from the law's own attributes.

    g: impulse ratio f/mu; breaks: psi where g is not smooth (ascending); psi_sat: psi beyond
    which g == 1 (or None); poly: `(c1, c2, c3)` of g below psi_sat (or None); kernel: the
    closed forms it allows, `"clipped"` (`g = min(psi/7, 1)`: the clipped Gaussian mean),
    `"cubic"` (a cubic below `psi_sat`, 1 beyond: truncated moments and the analytic tail) or
    `None` (g by nodes); kind: `"rigid"`, `"wu"` or `"user"` (the default node count only).
    """

    def __init__(self, kind, g, breaks, psi_sat, poly=None, kernel=None):
        self.kind, self.g, self.breaks, self.psi_sat, self.poly = kind, g, breaks, psi_sat, poly
        self.kernel = kernel


def _law_info(law, dtype) -> _Law:
    """What the integrator needs of a resolved law (:func:`jaxbc.collision.resolve_law`)."""
    breaks = tuple(jnp.asarray(b, dtype) for b in (getattr(law, "psi_breaks", ()) or ()))
    sat = getattr(law, "psi_sat", None)
    psi_sat = None if sat is None else jnp.asarray(sat, dtype)
    poly = getattr(law, "polynomial", None) if sat is not None else None
    kernel = None
    if poly is not None:
        clipped = tuple(poly) == (1.0 / 7.0, 0.0, 0.0) and isinstance(sat, float) and sat == 7.0
        kernel = "clipped" if clipped else "cubic"
    return _Law(law_kind(law), law.g, breaks, psi_sat, poly=poly, kernel=kernel)


# --------------------------------------------------------------------------------------------
# Inner means M(v, a)/v, planar, closed form


def _rigid_a_coefficients(v, n_terms):
    """Per-point factors of the small-`a` series of the rigid planar `M(v, a)/v`.

    `M(v, a) = int_0^a [Phi(s + v) - Phi(s - v)] ds`; its Taylor series in `a` is
    `a erf(v/sqrt2) - 2 N(v) sum_j He_{2j-1}(v) a^(2j+1) / (2j+1)!`, so
    `M/v = a (E - 2 N(v) sum_j Q_j(v) a^(2j) / (2j+1)!)` with `E = erf(v/sqrt2)/v` and
    `Q_j = He_{2j-1}(v)/v`, a polynomial (no division by `v`, exact at `v = 0`).
    `v` is constant over the outer integral: `(E, 2 N(v), Q_1..Q_J)` are computed once
    per point (not at each node). Recurrences: `Q_1 = E_0 = 1`,
    `Q_{j+1} = E_{2j} - 2j Q_j`, `E_{2j+2} = v^2 Q_{j+1} - (2j+1) E_{2j}` (`E_n = He_n(v)`
    for even `n`).
    """
    vc = jnp.minimum(v, 40.0)  # beyond, N(v) underflows and the powers would overflow
    v2 = vc * vc
    q, e = jnp.ones_like(v), v2 - 1.0  # Q_1, E_2
    qs = [q]
    for j in range(1, n_terms):
        q = e - 2 * j * q
        e = v2 * q - (2 * j + 1) * e
        qs.append(q)
    return _slide_factor(v, "planar"), 2.0 * _N(v), tuple(qs)


def _rigid_planar_mean(v, a, s: _Settings, a_coef):
    """`M(v, a) / v` for the rigid body, `M = E[clip(w, -a, a)]`, `w ~ N(v, 1)`.

    Three branches, chosen per node, each free of cancellation where it is used:

    * `a < a_rigid`: the series in `a` (:func:`_rigid_a_coefficients`,
      any `v`);
    * `v < v_rigid`: the series in `v`,
      `M/v = erf(a/sqrt2) - 2 N(a) sum_j He_{2j-1}(a) v^(2j) / (2j+1)!`;
    * otherwise `M = min(a, v) - psi(-|a - v|) + psi(-a - v)`, `psi(x) = x P(x) + N(x)`.
      Its terms are `O(N(0))` while `M ~ min(a, 1) min(v, 1)`: it loses
      `log10(1 / (min(a, 1) min(v, 1)))` digits, so in float32 it is used only for
      `a, v >= 0.5` (it cost 6e-3 at `v = 0.03`, `k = 1e-4`). In float64 the switches
      are `v = 1e-3` and `a = 0.1` (5 terms): without the `a` series the loss grew
      like `1/k` below `k = 1e-3` (1.8e-6 at `k = 1e-8`, negative values at 1e-18).

    The v-series and the closed form share the two erfc and exp calls.
    """
    small_v = v < s.v_rigid
    small = small_v
    if s.a_series:
        small_a = a < s.a_rigid
        small = small_v & ~small_a
    # every branch sees arguments for which it is finite, gradients included (double where)
    vd = jnp.where(small_v, s.v_rigid, v)
    y1 = jnp.where(small, a, jnp.abs(a - vd))
    y2 = a + vd
    e1 = erfc(y1 / _SQRT2)
    n1 = _N(y1)
    e2 = erfc(y2 / _SQRT2)
    n2 = _N(y2)
    big = jnp.minimum(a, vd) - (n1 - 0.5 * y1 * e1) + (n2 - 0.5 * y2 * e2)
    direct = big / vd
    # series in v: He_{2j-1}(a) by He_{n+1} = a He_n - n He_{n-1} (a <= 40: beyond, N(a)
    # underflows and the powers would overflow)
    vs = jnp.where(small, v, 0.0)
    ac = jnp.minimum(a, 40.0)
    v2 = vs * vs
    he_prev, he = jnp.ones_like(a), ac  # He_0, He_1
    vp = v2
    acc = jnp.zeros_like(a)
    for j in range(1, s.v_series + 1):
        acc = acc + he * vp / math.factorial(2 * j + 1)
        if j < s.v_series:
            vp = vp * v2
            he_next = ac * he - (2 * j - 1) * he_prev  # He_{2j}
            he_prev, he = he_next, ac * he_next - 2 * j * he  # He_{2j}, He_{2j+1}
    out = jnp.where(small, (1.0 - e1) - 2.0 * n1 * acc, direct)
    if not s.a_series:
        return out
    # series in a, Horner in a^2 with the per-point Q_j (_rigid_a_coefficients)
    E, two_n, qs = a_coef
    as_ = jnp.where(small_a, a, 0.0)
    a2 = as_ * as_
    acc_a = qs[-1] / math.factorial(2 * len(qs) + 1)
    for j in range(len(qs) - 1, 0, -1):
        acc_a = acc_a * a2 + qs[j - 1] / math.factorial(2 * j + 1)
    return jnp.where(small_a, as_ * (E - two_n * (acc_a * a2)), out)


def _trunc_moments(lo, hi, v):
    """`E[w^j 1{lo < w < hi}]`, `j = 0..3`, `w ~ N(v, 1)`."""
    al, be = lo - v, hi - v
    # Q(al) - Q(be) for al > 0, else Phi(be) - Phi(al) = Q(-be) - Q(-al) (no cancellation):
    # the same two erfc calls, chosen by their arguments, not four
    pos = al > 0
    q = _Q(jnp.stack([jnp.where(pos, al, -be), jnp.where(pos, be, -al)]))
    m0 = q[0] - q[1]
    na, nb = _N(al), _N(be)
    m1 = na - nb
    m2 = m0 + al * na - be * nb
    m3 = 2.0 * m1 + al * al * na - be * be * nb
    t1 = m1 + v * m0
    t2 = m2 + 2.0 * v * m1 + v * v * m0
    t3 = m3 + 3.0 * v * m2 + 3.0 * v * v * m1 + v**3 * m0
    return t1, t2, t3


def _wu_planar_M(v, a, psi_c, poly):
    c1, c2, c3 = poly
    b = a * psi_c / 7.0
    zero = jnp.zeros_like(b)
    lo = jnp.stack([zero, -b], axis=-1)  # [0, b] and [-b, 0]
    hi = jnp.stack([b, zero], axis=-1)
    # beyond v = b + 50 the moments vanish (N underflows); the clamp keeps v^3 finite (float32
    # overflowed for r > 1e15: NaN)
    vm = jnp.minimum(v, b + 50.0)
    t1, t2, t3 = _trunc_moments(lo, hi, vm[..., None])
    inv_a = 1.0 / a
    slide = a * (_Q(b - v) - _Q(b + v))
    poly = (
        7.0 * c1 * (t1[..., 0] + t1[..., 1])
        + 49.0 * c2 * inv_a * (t2[..., 0] - t2[..., 1])
        + 343.0 * c3 * inv_a**2 * (t3[..., 0] + t3[..., 1])
    )
    # small b: the moments cancel; Gauss-Legendre (8 nodes) on the odd part over [0, b] instead,
    # int_0^b h(w) N(w - v) (1 - exp(-2 w v)) dw, exact to rounding for b <= 1
    x, wts = gauss_legendre(8)
    x = jnp.asarray(x, a.dtype)
    wts = jnp.asarray(wts, a.dtype)
    bs = jnp.minimum(b, 1.0)[..., None]
    w = 0.5 * bs * (x + 1.0)
    ia = inv_a[..., None]
    vv = v[..., None]
    h = ((343.0 * c3 * ia * w + 49.0 * c2) * ia * w + 7.0 * c1) * w
    gl = 0.5 * bs[..., 0] * jnp.sum(wts * h * _N(w - vv) * (-jnp.expm1(-2.0 * w * vv)), axis=-1)
    poly = jnp.where(b < 1.0, gl, poly)
    return poly + slide


def _half_moments(b, m_max):
    """`mu_m = int_0^b w^m N(w) dw` and `nu_m = int_b^inf w^m N(w) dw`, `m = 0..m_max`,
    `b >= 0`. `nu_m` by its upward recursion `nu_m = b^(m-1) N(b) + (m-1) nu_(m-2)` (positive
    terms; `b` clamped at 40, where both are complete to rounding). `mu_m`, below `b = 1`: the
    top two by their alternating series (terms below `2^-j/j!`), the rest by the downward
    recursion `mu_m = (mu_(m+2) + b^(m+1) N(b))/(m+1)` (positive terms); above, as
    `int_0^inf - nu_m` (the upward recursion for `mu_m` cancels like `mu_m`'s share of the
    whole moment)."""
    bc = jnp.minimum(b, 40.0)
    nb = _N(bc)
    pw = [jnp.ones_like(b), bc]  # b^m
    for _ in range(2, m_max + 2):
        pw.append(pw[-1] * bc)
    nu = [_Q(bc), nb]
    for m in range(2, m_max + 1):
        nu.append(pw[m - 1] * nb + (m - 1) * nu[m - 2])
    small = b < 1.0
    bs = jnp.where(small, bc, 0.0)
    b2 = bs * bs
    top = {}
    for m in (m_max - 1, m_max):
        ser = jnp.zeros_like(b)
        for j in range(17, -1, -1):  # Horner in -b^2/2
            ser = ser * (-0.5 * b2) + 1.0 / (math.factorial(j) * (2 * j + m + 1))
        top[m] = _INV_SQRT_2PI * jnp.where(small, pw[m + 1], 0.0) * ser
    nbs = jnp.where(small, nb, 0.0)
    mu_small = [None] * (m_max + 1)
    mu_small[m_max - 1], mu_small[m_max] = top[m_max - 1], top[m_max]
    for m in range(m_max - 2, -1, -1):
        mu_small[m] = (mu_small[m + 2] + pw[m + 1] * nbs) / (m + 1)
    mu = []
    for m in range(m_max + 1):
        full = 2.0 ** (0.5 * m) * math.gamma(0.5 * (m + 1)) / (2.0 * math.sqrt(math.pi))
        mu.append(jnp.where(small, mu_small[m], full - nu[m]))
    return mu, nu


def _wu_planar_series(v, a, psi_c, poly):
    """`M(v, a)/v` for small `v` by its Taylor series in `v` (even): with `H` the odd
    `h(w) 1{|w| < b} + a sign(w) 1{|w| > b}` (`M = E[H(w)]`, `w ~ N(v, 1)`),
    `M/v = e^(-v^2/2) sum_j v^(2j)/(2j+1)! 2 int_0^inf H(w) w^(2j+1) N(w) dw` (from
    `N(w - v) - N(w + v) = 2 N(w) e^(-v^2/2) sinh(wv)`), every term positive and no division by
    `v`: the closed form's `M/v` loses `eps/v` in value and `3 eps/v^2` in its second
    derivative (its Hessian asymmetric by 8e4 eps at `r = 3e-3`). Terms: 9 (float64), 6 (float32),
    below rounding for `v <= 0.25` (the `j`-th is below `(v^2/2)^j / j!`)."""
    c1, c2, c3 = poly
    n_terms = 9 if jnp.finfo(v.dtype).bits >= 64 else 6
    b = a * psi_c / 7.0
    mu, nu = _half_moments(b, 2 * n_terms + 2)
    inv_a = 1.0 / a
    v2 = v * v
    acc = jnp.zeros_like(v * a)
    for j in range(n_terms - 1, -1, -1):  # Horner in v^2
        m = 2 * j + 1
        coef = 7.0 * c1 * mu[m + 1] + inv_a * (
            49.0 * c2 * mu[m + 2] + 343.0 * c3 * inv_a * mu[m + 3]
        )
        acc = acc * v2 + (2.0 / math.factorial(m)) * (coef + a * nu[m])
    return jnp.exp(-0.5 * v2) * acc


def _wu_planar_mean(v, a, small, v0, law: _Law):
    vd = jnp.where(small, v0, v)
    a = jnp.maximum(a, jnp.finfo(a.dtype).tiny ** 0.25)
    direct = _wu_planar_M(vd, a, law.psi_sat, law.poly) / vd
    vs = jnp.where(small, v, 0.0)
    return jnp.where(small, _wu_planar_series(vs, a, law.psi_sat, law.poly), direct)


# --------------------------------------------------------------------------------------------
# Inner means by quadrature (any law; full kinematics)


def _inner_quadrature(v, a, law: _Law, kinematics, m, L):
    """`M(v, a)/v` by Gauss–Legendre over `|w|` in the window, split at the law's kinks.

    `v` and `a` broadcast; returns their broadcast shape. `v = 0` gives the limit.
    """
    x, w = gauss_legendre(m)
    dtype = a.dtype
    x = jnp.asarray(x, dtype)
    w = jnp.asarray(w, dtype)
    v, a = jnp.broadcast_arrays(v, a)
    a = jnp.maximum(a, jnp.finfo(dtype).tiny ** 0.5)  # a = 0 only on zero-width panels
    extra = 1.5 if kinematics == "full" else 0.0
    # the pieces in offsets d = |w| - v from the centre: the Gaussian factor exp(-d^2/2) is
    # then exact to rounding at large v (|w| - v would cancel, and so would its derivative)
    lo = jnp.maximum(-v, -L)
    # the window's end |w| = sqrt(v^2 + c^2) + L + extra, c = 1/4 (not v + L + extra): even
    # and smooth in v at 0, so the rule's slope there is exactly 0, and within 1.3e-2 of
    # v + L + extra beyond v = 2.5 (the rule's accuracy); as an offset, c^2/(sqrt(.) + v)
    hi = _C_END**2 / (jnp.sqrt(v * v + _C_END**2) + v) + (L + extra)
    # pieces: the window split at the centre v (halves the length each rule must resolve) and
    # at the law's kinks |w| = a psi_b / 7
    kinks = [a * b / 7.0 for b in law.breaks]

    def nodes(lo, cuts, hi):
        cuts = jnp.sort(jnp.stack(cuts, axis=-1), axis=-1)
        cuts = jnp.clip(cuts, lo[..., None], hi[..., None])
        p = jnp.concatenate([lo[..., None], cuts], axis=-1)  # piece starts (..., P)
        q = jnp.concatenate([cuts, hi[..., None]], axis=-1)  # piece ends
        h = 0.5 * (q - p)
        shape = p.shape[:-1] + (p.shape[-1] * m,)
        at = (p[..., None] + h[..., None] * (x + 1.0)).reshape(shape)  # (..., P m)
        return at, (h[..., None] * w).reshape(shape)

    ds, wt = nodes(lo, [jnp.maximum(0.0, _CUT - v)] + [c - v for c in kinks], hi)
    an = a[..., None]
    vn = v[..., None]
    xs = jnp.maximum(vn + ds, 0.0)  # |w| nodes
    # for v < L the window starts at |w| = 0: the nodes in |w| itself, which then do not move
    # with v (through offsets, their derivatives in v cancel only to rounding, and d phi'/dr
    # at r = 0 was 1e-18, not 0)
    near_0 = (v < L)[..., None]
    zero = jnp.zeros_like(v)
    end = jnp.sqrt(v * v + _C_END**2) + (L + extra)
    xs_0, wt_0 = nodes(zero, [jnp.maximum(v, _CUT)] + kinks, end)
    xs = jnp.where(near_0, xs_0, xs)
    wt = jnp.where(near_0, wt_0, wt)
    ds = jnp.where(near_0, xs_0 - vn, ds)
    g = jnp.asarray(law.g(7.0 * xs / an), dtype)
    bad = jnp.any(~jnp.isfinite(g) | (g < 0), axis=-1)
    g = jnp.where(jnp.isfinite(g), g, 0.0)
    # Below x v = 1/8 (planar) or 1/2 (full) the densities are written even in v, with the
    # series of sinh(y)/y and I1(z)/z: the quotients' derivatives cancel there (eps/y^2: 3e-5
    # of the curvature at r = 1e-6), and the curvature at v = 0 is then phi''(0) exactly
    # (d phi'/dv is exactly 0 there).
    y = xs * vn
    even = jnp.exp(-0.5 * (xs * xs + vn * vn))  # N(x - v) e^(-x v) sqrt(2 pi)
    if kinematics == "planar":
        # [N(x - v) - N(x + v)] / v = 2 N(x) e^(-v^2/2) x sinh(x v)/(x v)
        #                           = N(x - v) 2x (1 - e^(-2 x v))/(2 x v)
        small = y < 0.125
        near = 2.0 * _INV_SQRT_2PI * even * xs * _sinhc_series(jnp.where(small, y, 0.0))
        far = _N(ds) * (2.0 * xs) * _expm1_quotient(2.0 * jnp.where(small, 1.0, y))
    else:
        # x^2 e^(-(x^2 + v^2)/2) I1(x v)/(x v) = x^2 e^(-(x - v)^2/2) I1e(z)/z
        small = y < 0.5
        near = xs * xs * even * _i1_over_series(jnp.where(small, y, 0.0))
        zl = jnp.where(small, 1.0, y)
        far = xs * xs * jnp.exp(-0.5 * ds * ds) * (i1e(zl) / zl)
    dens = jnp.where(small, near, far)
    total = jnp.sum(wt * an * g * dens, axis=-1)
    return total, bad


def _expm1_quotient(y):
    return -jnp.expm1(-y) / y


def _sinhc_series(y):
    """`sinh(y)/y = sum y^(2j)/(2j+1)!`, to rounding in float64 for `y < 1/8`."""
    y2 = y * y
    acc = jnp.full_like(y, 1.0 / math.factorial(11))
    for j in range(4, -1, -1):
        acc = 1.0 / math.factorial(2 * j + 1) + y2 * acc
    return acc


def _i1_over_series(z):
    """`I_1(z)/z = sum (z^2/4)^j / (2 j! (j+1)!)`, to rounding for `z < 1/2`."""
    q = 0.25 * z * z
    acc = jnp.full_like(z, 1.0 / (2 * math.factorial(7) * math.factorial(8)))
    for j in range(6, -1, -1):
        acc = 1.0 / (2 * math.factorial(j) * math.factorial(j + 1)) + q * acc
    return acc


# --------------------------------------------------------------------------------------------
# Sliding and tail pieces of the outer integral, in closed form


def _slide_factor(v, kinematics):
    """`E[sign w] / v` (planar) or `E[w_1/|w|] / v` (full) at the clamped `v`."""
    if kinematics == "planar":
        return erf_over_x(v / _SQRT2) / _SQRT2  # series at small v: finite gradients
    x = 0.25 * v * v
    e0, e1 = _i0e_i1e(x)
    bessel = math.sqrt(math.pi / 8.0) * (e0 + e1)
    # large v: the asymptotic series (to 2e-18 at v = 200, 2e-10 at v = 20). The Bessel form is
    # right in value but its derivative, through i0e' = i1e - i0e, cancels ~log10(v^2) digits
    # (an error 0.017 of d ln phi'/d ln r at r = 1000 in float32).
    big = v >= _v_asymptotic(v.dtype)
    vb = jnp.where(big, v, 1e3)
    u = 1.0 / (vb * vb)
    asym = (1.0 - u * (0.5 + u * (0.375 + u * 0.9375))) / vb
    return jnp.where(big, asym, bessel)


def _i0e_i1e(x):
    """`(e^-x I_0(x), e^-x I_1(x))`, `x >= 0`, by their series below `x = 1/2`: the
    derivatives of `i0e`, `i1e` at `x = 0` take `sign(0) = 0` (not the limit 1), which put a
    jump in the curvature of `phi'` at `r = 0` (full kinematics)."""
    small = x < 0.5
    xs = jnp.where(small, x, 0.0)
    q = 0.25 * xs * xs
    s0 = jnp.full_like(x, 1.0 / math.factorial(8) ** 2)
    s1 = jnp.full_like(x, 1.0 / (math.factorial(8) * math.factorial(9)))
    for j in range(7, -1, -1):
        s0 = 1.0 / math.factorial(j) ** 2 + q * s0
        s1 = 1.0 / (math.factorial(j) * math.factorial(j + 1)) + q * s1
    ex = jnp.exp(-xs)
    xl = jnp.where(small, 1.0, x)
    return jnp.where(small, ex * s0, i0e(xl)), jnp.where(small, ex * (0.5 * xs) * s1, i1e(xl))


def _v_cut(dtype):
    """`v` below which quotients by `v` use their series (`v^2` stays normal)."""
    return float(jnp.finfo(dtype).tiny) ** 0.25


def _v_asymptotic(dtype):
    """`v` above which the large-`v` expansions of the full-kinematics means are used."""
    return 200.0 if jnp.finfo(dtype).bits >= 64 else 20.0


def _mean_abs_full(v):
    """`E|w|`, `w ~ N((v, 0), I_2)` (the Rice mean); asymptotic series at large `v`
    (to 3e-23 at v = 200, 3e-13 at v = 20), whose derivative does not cancel."""
    x = 0.25 * v * v
    e0, e1 = _i0e_i1e(x)
    bessel = math.sqrt(math.pi / 2.0) * ((1.0 + 2.0 * x) * e0 + 2.0 * x * e1)
    big = v >= _v_asymptotic(v.dtype)
    vb = jnp.where(big, v, 1e3)
    u = 1.0 / (vb * vb)
    asym = vb + (0.5 + u * (0.125 + u * (0.1875 + u * 75.0 / 128.0))) / vb
    return jnp.where(big, asym, bessel)


def _tail_rigid_wu(v, k, T, law: _Law, kinematics, sf, rolled=False):
    """`int_T^inf N(t) M(v, k t)/v dt` where `M` is a polynomial in `1/(kt)`; `sf` is
    :func:`_slide_factor` at `v` (the caller's, shared)."""
    qt = _Q(T)
    if law.kernel == "clipped":
        return qt
    c1, c2, c3 = law.poly
    if kinematics == "planar":
        # E[w|w|]/v and E[w^3]/v, w ~ N(v, 1); sf = E[sign w]/v = erf(v/sqrt2)/(sqrt2 v)
        m2 = (v * v + 1.0) * sf + 2.0 * _N(v)
        m3 = v * v + 3.0
    else:
        m2 = _mean_abs_full(v) + sf  # E[|w| w1]/v = E|w| + E[w1/|w|]/v
        m3 = v * v + 4.0
    Ts = jnp.maximum(T, jnp.finfo(T.dtype).tiny ** 0.25)
    inv_t = 0.5 * _INV_SQRT_2PI * _exp1(0.5 * Ts * Ts, rolled)  # int_T^inf N/t
    inv_t2 = _N(Ts) / Ts - _Q(Ts)  # int_T^inf N/t^2
    return 7.0 * c1 * qt + 49.0 * c2 * m2 * inv_t / k + 343.0 * c3 * m3 * inv_t2 / (k * k)


# --------------------------------------------------------------------------------------------
# The integrator


def _phi_prime(r, k, law: _Law, kinematics, n, rolled=False):
    dtype = r.dtype
    st = _settings(dtype)
    L, T_max, v0, v_max = st.L, st.T_max, st.v0, st.v_max
    r_inf = jnp.isinf(r)
    r = jnp.where(r_inf, 1.0, r)  # r = +-inf is the limit 0, set at the end (finite gradients)
    # |r| as r times a sign that is never 0: d|r|/dr = 1 at r = 0, so that the curvature of the
    # even phi'(|r|) there is phi''(0), not 0; its slope phi'(0) * 1 is exactly 0 (every
    # piece is even in v to the last bit near v = 0). Not sqrt(r^2): r^2 overflows float32
    # for |r| > 1.8e19 (NaN gradients).
    ra = r * jnp.where(r < 0, -1.0, 1.0)
    v = _SQRT3 * ra
    # Large v: the spread of w (1) is negligible against v, and phi' is a function of v/k alone
    # (docs/model.md, Section 10), so (v, k) -> (v_max, k v_max/v). The old clamp v = v_max kept
    # k: phi' stuck at its value for r = v_max/sqrt3 (1.7x too large at r = 1e150).
    big_v = ra > v_max / _SQRT3
    k = jnp.where(big_v, _k_at_v_max(k, jnp.where(big_v, ra, 1.0), v_max / _SQRT3), k)
    v = jnp.where(big_v, v_max, v)
    # Large k: phi' = its k -> inf limit + O(v/k) (Section 4.4), below rounding beyond k_max
    # once v <= v_max; the clamp keeps k^2 in the tail finite (NaN gradients at k = 1e308)
    k = jnp.minimum(k, st.k_max)
    # Small k: every collision slides to O(k^2) relative (docs/model.md, Section 4.4), so
    # phi' = (2/7) k E[s]/(sqrt(2 pi) v) for every law with psi_sat; below k_lin that is exact to
    # rounding, and the integrator (whose closed forms cancel there) is not used. This also
    # gives k = 0 its derivative and keeps subnormal k (flushed to 0 by some ops only) away.
    # Laws without psi_sat (g need not tend to 1) keep phi' = 0 below the smallest normal k.
    k_lin = st.k_lin if law.psi_sat is not None else float(jnp.finfo(dtype).tiny)
    kz = k >= k_lin
    ks = jnp.where(kz, k, 1.0)
    sf = _slide_factor(v, kinematics)
    small = v < v0

    if law.kernel == "clipped" and kinematics == "planar":
        a_coef = _rigid_a_coefficients(v, st.a_series) if st.a_series else None
        mean = lambda vv, a: (_rigid_planar_mean(vv, a, st, a_coef), False)  # noqa: E731
    elif law.kernel == "cubic" and kinematics == "planar":
        mean = lambda vv, a: (_wu_planar_mean(vv, a, small, v0, law), False)  # noqa: E731
    else:
        mean = lambda vv, a: _inner_quadrature(vv, a, law, kinematics, _inner_nodes(n), L)  # noqa: E731

    extra = 1.5 if kinematics == "full" else 0.0
    ref = law.psi_sat if law.psi_sat is not None else (law.breaks[-1] if law.breaks else 7.0)
    scale = 7.0 / ref
    t_lo = jnp.minimum(scale * jnp.maximum(v - L, 0.0) / ks, T_max)
    # the window's end moves with sqrt(v^2 + c^2) ~ v, not v: even and smooth in r at r = 0
    # (with v, the rule's end has a kink there and its curvature in r is off by up to 4e-5)
    t_hi_raw = scale * (jnp.sqrt(v * v + _C_END**2) + L + extra) / ks
    t_hi = jnp.minimum(t_hi_raw, T_max)
    if law.psi_sat is not None:  # every collision slides below t_lo: closed form
        # N(0) - N(t_lo) = N(0) (1 - exp(-t_lo^2/2)), without cancellation at small t_lo
        slide = ks * sf * (_INV_SQRT_2PI * -jnp.expm1(-0.5 * t_lo * t_lo))
    else:
        slide = jnp.zeros_like(v)
    use_gh = ks < 1.0

    xg, wg = gauss_legendre(n)
    th, wh = halfrange_gauss_hermite(n)
    wh = wh * np.exp(0.5 * th * th)  # weights for the integrand N(t) f(t) itself
    half = 0.5 * (t_hi - t_lo)
    analytic_tail = law.kernel is not None
    if analytic_tail:
        tail = jnp.where(use_gh, 0.0, _tail_rigid_wu(v, ks, t_hi_raw, law, kinematics, sf, rolled))
    else:
        tail = jnp.zeros_like(v)
    gh_start = t_lo if law.psi_sat is not None else jnp.zeros_like(t_lo)

    def panels(xi, wi, ti, whi):
        """(t, weight) of node i in each panel of the outer integral."""
        # window: half-range Gauss-Hermite from its start (k < 1) or Gauss-Legendre on it
        out = [
            (
                jnp.where(use_gh, gh_start + ti, t_lo + half * (xi + 1.0)),
                jnp.where(use_gh, whi, half * wi),
            )
        ]
        if law.psi_sat is None:  # no closed form below t_lo: Gauss-Legendre on [0, t_lo]
            out.append((0.5 * t_lo * (xi + 1.0), jnp.where(use_gh, 0.0, 0.5 * t_lo * wi)))
        if not analytic_tail:  # half-range Gauss-Hermite on [t_hi, inf)
            out.append((t_hi + ti, jnp.where(use_gh, 0.0, whi)))
        return out

    def body(carry, node):
        acc, bad = carry
        for t, wt in panels(*node):
            m, b = mean(v, ks * t)
            acc = acc + wt * _N(t) * m
            bad = bad | b
        return (acc, bad), None

    consts = tuple(jnp.asarray(c, dtype) for c in (xg, wg, th, wh))
    init = (jnp.zeros_like(v), jnp.zeros(v.shape, bool))
    (integral, bad), _ = jax.lax.scan(body, init, consts)

    phi = (2.0 / 7.0) * (slide + integral + tail)
    linear = (2.0 / 7.0) * _INV_SQRT_2PI * sf * k if law.psi_sat is not None else 0.0
    phi = jnp.where(kz, phi, linear)
    phi = jnp.where(r_inf, 0.0, phi)
    if law.kernel is None:  # g evaluated at the nodes: it must be finite and >= 0 there
        if is_concrete(bad) and bool(np.any(np.asarray(bad))):
            raise ValueError(
                "the law's impulse ratio g(psi) is not finite or is negative at some "
                "quadrature points; g must map psi >= 0 to finite values >= 0."
            )
        phi = nan_where(bad, phi)
    return phi


def quadrature_phi_prime(r, k, law, kinematics: str, nodes: int | None = None, rolled=False):
    """`phi'` by quadrature for checked float arrays `r`, `k` and a resolved law (`rolled`:
    the series loops as scans, a smaller program for a few points)."""
    r, k = jnp.broadcast_arrays(r, k)
    info = _law_info(law, r.dtype)
    n = DEFAULT_NODES[(info.kind, kinematics)] if nodes is None else check_nodes(nodes)
    return _phi_prime(r, k, info, kinematics, n, rolled)
