"""Hard inputs, references and settings for the property suite (tests/test_domain_properties.py).

The rows of docs/domain.md are checked on arrays of `N` generated values evaluated in one
vectorised call, so that each function compiles once per dtype and mode. The references here
are limits derived on paper (docs/domain.md, "Limits used as references"), independent of the
library's code.
"""

from __future__ import annotations

import functools
import math

import numpy as np
from hypothesis import HealthCheck, Phase, settings
from hypothesis import strategies as st
from scipy import special as sp

#: Values per generated example: every example is one vectorised call of this fixed shape.
N = 128

#: Examples per property: derandomized (a fixed seed), no example database, no deadline (the
#: first example of each property includes the compilation). No shrinking: an array of `N`
#: values shrinks for minutes; the failure message lists the offending entries themselves
#: (each a minimal input), see `report` in tests/test_domain_properties.py.
DOMAIN_SETTINGS = settings(
    max_examples=4,
    derandomize=True,
    database=None,
    deadline=None,
    phases=(Phase.explicit, Phase.reuse, Phase.generate),
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
)
#: For the costlier properties (full kinematics, gradients of the quadrature, solvers).
FEW_SETTINGS = settings(DOMAIN_SETTINGS, max_examples=2)

#: Inputs tried in this process, per property (test id -> count).
TRIED: dict[str, int] = {}


def count(test_id: str, n: int) -> None:
    """Record `n` more inputs tried by the property `test_id`."""
    TRIED[test_id] = TRIED.get(test_id, 0) + int(n)


def plan(per_example: int, examples=DOMAIN_SETTINGS):
    """Declare the inputs one run of a property test tries: `per_example` per example, times
    the examples of `examples` (a hypothesis `settings`, an `int`, or a function of the test's
    parameters returning either). The test then asserts it tried at least that many itself
    (independent of test order and process, so of xdist), and `planned_total` sums the plans
    over every parametrisation of a module."""

    def examples_of(params) -> int:
        fixed = isinstance(examples, int | settings)  # a settings object is callable too
        ex = examples if fixed else examples(**params)
        return int(getattr(ex, "max_examples", ex))

    def deco(fn):
        @functools.wraps(fn)
        def wrapper(**params):
            before = sum(TRIED.values())
            fn(**params)
            want = examples_of(params) * per_example
            tried = sum(TRIED.values()) - before
            assert tried >= want, f"{fn.__name__} tried {tried} inputs, planned {want}"

        wrapper._domain_plan = lambda params: examples_of(params) * per_example
        return wrapper

    return deco


def planned_total(namespace: dict) -> int:
    """The inputs planned by the `plan`-decorated tests in `namespace` (a module's globals),
    summed over the product of their `pytest.mark.parametrize` argument lists."""
    total = 0
    for fn in namespace.values():
        if not callable(getattr(fn, "_domain_plan", None)):
            continue
        grids = [{}]
        for mark in getattr(fn, "pytestmark", []):
            if mark.name != "parametrize":
                continue
            names, values = mark.args[0], mark.args[1]
            names = [n.strip() for n in names.split(",")] if isinstance(names, str) else names
            rows = [dict(zip(names, v if len(names) > 1 else (v,), strict=True)) for v in values]
            grids = [{**g, **row} for g in grids for row in rows]
        total += sum(fn._domain_plan(g) for g in grids)
    return total


def edges(dtype) -> list[float]:
    """The non-negative edge values of a dtype: 0, the smallest subnormal and normal numbers,
    a few decades, the largest finite. Signs, inf and NaN are added by the strategies."""
    fi = np.finfo(dtype)
    sub = float(np.nextafter(dtype(0), dtype(1)))
    vals = [0.0, sub, 2 * sub, float(fi.tiny), 1e-300, 1e-150, 1e-38, 1e-30, 1e-18, 1e-15]
    vals += [1e-10, 1e-8, 1e-4, 0.1, 0.5, 1.0, 1.0 - float(fi.eps), 2.9, 7.0, 10.0, 1e3, 1e4]
    vals += [1e8, 1e15, 1e30, 1e38, 1e150, 1e300, float(fi.max)]
    out = sorted({float(dtype(v)) for v in vals if np.isfinite(dtype(v))})
    return out


def magnitudes(dtype, lo: float = 0.0, hi: float = math.inf, *, lo_open=False, hi_open=False):
    """Non-negative floats of `dtype` in `[lo, hi]`: edge values and log-uniform values over
    the whole range (every decade equally likely), as Python floats exactly representable."""
    fi = np.finfo(dtype)
    top = min(hi, float(fi.max))
    bottom = max(lo, float(np.nextafter(dtype(0), dtype(1))))

    def ok(x: float) -> bool:
        if lo_open and x <= lo or x < lo:
            return False
        return not (hi_open and x >= hi or x > hi)

    picked = [v for v in edges(dtype) if ok(v)]
    if ok(hi) and math.isfinite(hi):
        picked.append(float(dtype(hi)))
    if ok(lo):
        picked.append(float(dtype(lo)))
    strategies = [st.sampled_from(sorted(set(picked)))] if picked else []
    if bottom < top:
        e_lo, e_hi = math.log10(bottom), math.log10(top)

        def from_exponent(e: float) -> float:
            x = 10.0 ** min(e, 308.0) * 10.0 ** max(e - 308.0, 0.0) if e < e_hi else top
            return float(dtype(min(max(x, bottom), top)))

        strategies.append(st.floats(e_lo, e_hi).map(from_exponent))
    return st.one_of(*strategies).filter(ok)


def hard_array(
    dtype,
    lo: float = 0.0,
    hi: float = math.inf,
    *,
    signed: bool = False,
    lo_open: bool = False,
    hi_open: bool = False,
    inf: bool = False,
):
    """Arrays of `N` hard values of `dtype`: magnitudes in `[lo, hi]`, with random signs when
    `signed` (then the domain is `|x| in [lo, hi]`), and `+-inf` mixed in when `inf`."""
    elem = magnitudes(dtype, lo, hi, lo_open=lo_open, hi_open=hi_open)
    if signed:
        elem = st.tuples(elem, st.booleans()).map(lambda t: -t[0] if t[1] else t[0])
    if inf:
        elem = st.one_of(elem, st.sampled_from([math.inf, -math.inf] if signed else [math.inf]))
    return st.lists(elem, min_size=N, max_size=N).map(lambda xs: np.asarray(xs, dtype))


def bad_mask():
    """Boolean masks of length `N` marking the entries to spoil (at least one)."""
    return st.lists(st.booleans(), min_size=N, max_size=N).map(np.asarray).filter(np.any)


# ---- references derived on paper (docs/domain.md, "Limits used as references") -------------

SQRT_2PI = math.sqrt(2.0 * math.pi)


def full_mean_cosine(v):
    """`E[w_1/|w|]` for `w ~ N((v, 0), I_2)`: `sqrt(pi/8) v e^(-x) (I_0(x) + I_1(x))`,
    `x = v^2/4` (a Rice distribution's mean cosine), with its asymptotic series for large `x`."""
    v = np.abs(np.asarray(v, np.float64))
    with np.errstate(over="ignore", invalid="ignore"):
        x = v * v / 4.0
        small = x < 1e6
        xs = np.where(small, x, 1.0)
        exact = math.sqrt(math.pi / 8.0) * v * (sp.ive(0, xs) + sp.ive(1, xs))
        xl = np.where(small, 1.0, x)
        asym = 1.0 - 1.0 / (8.0 * xl) - 3.0 / (128.0 * xl * xl)  # 2 sqrt(pi/8) v / sqrt(2 pi x) = 1
    return np.where(small, exact, asym)


def sliding_limit(r, k, kinematics: str):
    """`phi'` when every collision slides (`g = 1`): `(2k / (7 sqrt(2 pi))) m(v) / v`, `v = sqrt3
    r`, `m = erf(v/sqrt2)` (planar) or `E[w_1/|w|]` (full). It is the limit `k -> 0` at any `r`
    (relative error O(k^2)) and `r -> inf` at fixed `k` (exponentially small once `v >= 50 (1+k)`),
    for every law with `g = 1` beyond a finite `psi_sat` (rigid: 7, Wu: 5.79)."""
    r = np.abs(np.asarray(r, np.float64))
    k = np.asarray(k, np.float64)
    with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
        v = math.sqrt(3.0) * r  # inf for |r| > max/sqrt3: only m(v) = 1 is taken from it
        # k/v as (k/|r|)/sqrt3: at r = -1.8e308, k = 1e30 the quotient 5.6e-279 is normal where
        # 1/v is not (v overflows, and 1/|r| is subnormal, losing k's digits)
        k_over_v = np.where(r > 0, k / np.where(r > 0, r, 1.0), 0.0) / math.sqrt(3.0)
        if kinematics == "planar":
            m = sp.erf(v / math.sqrt(2))
            tiny_v = math.sqrt(2.0 / math.pi) * k
        else:
            m = full_mean_cosine(v)
            tiny_v = math.sqrt(math.pi / 8.0) * k
        m_k_over_v = np.where(v < 1e-8, tiny_v, m * k_over_v)
        return 2.0 / (7.0 * SQRT_2PI) * m_k_over_v


#: `phi'(r, inf)`, every finite `r` (no collision slides): `g'(0)`, i.e. 1/7 for the rigid law
#: (both kinematics), Eq. 21's linear coefficient 0.094 for Wu et al.
NO_SLIDING_LIMIT = {"rigid": 1.0 / 7.0, "wu": 0.094}

#: Upper bounds of `phi'` over all `r` and `k`: rigid `phi'(0, inf) = 1/7` (both kinematics);
#: Wu et al. exceed it (their `g(psi)/psi` peaks above 1/7): the maximum measured with the
#: quadrature on a dense grid, rounded up (docs/domain.md).
BOUND = {"rigid": 1.0 / 7.0, "wu": 0.153}


def rigid_planar_d_rphi_dr(r, k):
    """`d (r phi') / dr = (4/7) T(c v, k)`, `c = 1/sqrt(1+k^2)`, `v = sqrt3 r` (docs/model.md),
    rigid law with the planar step, by SciPy's Owen's T (independent of the library)."""
    r = np.asarray(r, np.float64)
    k = np.asarray(k, np.float64)
    with np.errstate(over="ignore", divide="ignore"):  # the branch not taken (k = 0)
        c = np.where(k < 1e150, 1.0 / np.sqrt(1.0 + k * k), 1.0 / k)
    return (4.0 / 7.0) * owens_t(c * math.sqrt(3.0) * np.abs(r), k)


def owens_t(h, a):
    """Owen's `T(h, a)` for `h >= 0`, `a >= 0`: SciPy's for `a <= 1`, and for `a > 1` (where
    SciPy's loses accuracy as `a -> inf`) the reflection `T(h, a) = (P(h) Q(ah) + P(ah) Q(h))/2
    - T(ah, 1/a)`, `Q = 1 - P`, written without cancellation."""
    h = np.asarray(h, np.float64)
    a = np.asarray(a, np.float64)
    big = a > 1
    a_small = np.where(big, 1.0, a)
    a_big = np.where(big, a, 2.0)
    with np.errstate(over="ignore", invalid="ignore"):
        ah = h * a_big
        reflected = 0.5 * (sp.ndtr(h) * sp.ndtr(-ah) + sp.ndtr(ah) * sp.ndtr(-h))
        reflected = reflected - sp.owens_t(ah, 1.0 / a_big)
    # SciPy's T(h, a) is wrong for tiny a (T(5.02, 1.44e-192): 1.56e-200, where the expansion
    # below gives 7.61e-199, as mpmath's quadrature of the definition does) and loses digits
    # up to a ~ 1e-4 (6.6e-13 relative at T(5, 2e-5)). There, integrating the Taylor series of
    # `e^(-h^2 (1+x^2)/2)/(1+x^2)` in `x`:
    # `T = e^(-h^2/2) (a - c2 a^3/3 + c4 a^5/5) / (2 pi)`, `c2 = 1 + h^2/2`,
    # `c4 = 1 + h^2/2 + h^4/8`; the next term is `c6 a^7/7`, `c6 < 1 + h^6/48`: below 1e-17
    # relative for `a < 1e-3`, `h <= 5`, and where `h > 5` T is below 1e-6 of `phi'`.
    # (`e^(-h^2/2)` underflows to 0 beyond h = 40: h is capped there so that c4 stays finite)
    small = a < 1e-3
    a_t = np.where(small, a, 0.0)
    with np.errstate(over="ignore", invalid="ignore", under="ignore"):
        h2 = np.minimum(h, 40.0) ** 2
        c2, c4 = 1.0 + 0.5 * h2, 1.0 + 0.5 * h2 + 0.125 * h2 * h2
        a2 = a_t * a_t
        expansion = np.exp(-0.5 * h2) * a_t * (1.0 - a2 * (c2 / 3.0 - a2 * c4 / 5.0))
        expansion = expansion / (2.0 * math.pi)
    return np.where(big, reflected, np.where(small, expansion, sp.owens_t(h, a_small)))
