"""Second derivatives of the public functions (issue 23, class 2).

References, independent of the code under test:

- the exact method: second derivatives of the integral definition in mpmath
  (tests/reference/rigid_planar.py gives phi' and its first partials by quadrature at 40
  digits; their central differences at a step of 1e-12 are the second partials to ~1e-20);
- every other method: Richardson-extrapolated central differences of the method's own
  gradient, with the differences' own error estimate added to the tolerance.

Both `jax.hessian` (forward over reverse) and `jax.jacrev(jax.jacfwd(...))` (reverse over
forward) are compared, so that every `custom_jvp` rule is differentiated in both modes.
"""

from __future__ import annotations

import functools
import itertools

import jax
import jax.numpy as jnp
import mpmath as mp
import numpy as np
import pytest

import jaxbc
from tests.reference import rigid_planar

TOL = 1e-8


_COMPILED = {}


def _compiled(f, what, make):
    """One compiled `make(f)` per function and kind: a fresh `jax.jit(jax.grad(f))` at every
    point would compile again at every point."""
    key = (f, what)
    if key not in _COMPILED:
        _COMPILED[key] = jax.jit(make(f))
    return _COMPILED[key]


def _both_hessians(f, x):
    """`jax.hessian` (forward over reverse) and `jacrev(jacfwd)` (reverse over forward) at
    `x`, as an eager user gets them."""
    x = jnp.asarray(x, jnp.float64)
    return [np.asarray(jax.hessian(f)(x)), np.asarray(jax.jacrev(jax.jacfwd(f))(x))]


def _gradient_differences(f, x, h=1e-3, one_sided=()):
    """Columns of the Hessian by Richardson-extrapolated central differences of `grad f`
    (forward differences for the indices in `one_sided`: a domain edge), and their error
    estimate (the difference of the two step sizes)."""
    g = _compiled(f, "grad", jax.grad)
    x = np.asarray(x, float)
    n = x.size
    F, E = np.zeros((n, n)), np.zeros((n, n))
    for j in range(n):
        hj = h * max(1.0, abs(x[j]))
        e = np.zeros(n)
        e[j] = hj
        if j in one_sided:  # second-order forward differences at steps h and h/2
            g0, g1, g2, g3 = (np.asarray(g(x + s * e)) for s in (0.0, 0.25, 0.5, 1.0))
            d1 = (-3 * g0 + 4 * g2 - g3) / hj
            d2 = (-3 * g0 + 4 * g1 - g2) / (hj / 2)
        else:
            d1 = (np.asarray(g(x + e)) - np.asarray(g(x - e))) / (2 * hj)
            d2 = (np.asarray(g(x + e / 2)) - np.asarray(g(x - e / 2))) / hj
        F[:, j] = (4 * d2 - d1) / 3  # both are second order: Richardson
        E[:, j] = np.abs(d2 - d1)
    return F, E


def _assert_close(H, F, E, what, tol=TOL):
    """`|H - F| <= tol max(|F_ij|, 1e-2 max|F|) + E` entrywise (relative to the entry, or to
    the Hessian for entries below 1% of its largest), `H` finite and symmetric."""
    assert np.all(np.isfinite(H)), (what, H)
    scale = np.maximum(np.abs(F), 1e-2 * np.max(np.abs(F)))
    bad = np.abs(H - F) > tol * scale + E
    assert not np.any(bad), (what, H.tolist(), F.tolist())
    sym = np.maximum(np.abs(H), 1e-2 * np.max(np.abs(H)))
    assert np.all(np.abs(H - H.T) <= 1e-10 * sym), (what, H.tolist())


def _mp_second(r, k):
    """The Hessian of phi'(r, k) from mpmath's first partials, by central differences."""
    h = mp.mpf("1e-12")

    def partials(rr, kk):
        _, dr, dk = rigid_planar.phi_prime(rr, kk)
        return np.array([dr if rr >= 0 else -dr, dk], dtype=object)

    with mp.workdps(rigid_planar.DPS):
        r, k = mp.mpf(r), mp.mpf(k)
        col_r = (partials(r + h, k) - partials(r - h, k)) / (2 * h)
        col_k = (partials(r, k + h) - partials(r, k - h)) / (2 * h)
    return np.array([[float(col_r[0]), float(col_k[0])], [float(col_r[1]), float(col_k[1])]])


@pytest.mark.parametrize(
    "r,k", [(0.0, 0.5), (10.0, 0.5), (5.0, 0.01), (30.0, 0.01), (0.3, 3.0), (2.0, 0.05)]
)
def test_second_derivatives_exact_against_mpmath(r, k):
    """Regression (class 2): the Hessian of the exact method was NaN at r = 10, k = 0.5 (the
    derivative of sqrt(max(., 0)) in a discarded branch) and its curvature in r at r = 0 was
    0 (through |r| and sign(r)); `jacrev(jacfwd)` was NaN at r = 0."""
    f = lambda x: jaxbc.effective_specularity(x[0], x[1], method="exact")  # noqa: E731
    ref = _mp_second(r, k)
    for H in _both_hessians(f, [r, k]):
        _assert_close(H, ref, 0.0, (r, k))


@pytest.mark.parametrize("r", [0.3, 2.0, 5.0, 30.0])
def test_second_derivatives_exact_mixed_at_k_0(r):
    """Regression (class 2): at k = 0 d/dk (d phi'/dr) was 0 for 1 < sqrt(3/2) r < 6 (the
    zero-width piece of the integral was dropped with its derivative): it is the forward
    difference of mpmath's d phi'/dr in k."""
    f = lambda x: jaxbc.effective_specularity(x[0], x[1], method="exact")  # noqa: E731
    h = mp.mpf("1e-20")
    with mp.workdps(rigid_planar.DPS):
        d0 = rigid_planar.phi_prime(r, 0)[1]
        d1 = rigid_planar.phi_prime(r, h)[1]
        ref = float((d1 - d0) / h)
    for H in _both_hessians(f, [r, 0.0]):
        assert abs(H[0, 1] - ref) <= 1e-8 * abs(ref), (H, ref)
        assert abs(H[1, 0] - ref) <= 1e-8 * abs(ref), (H, ref)


METHODS = {
    "quadrature-rigid-planar": dict(method="quadrature"),
    "quadrature-wu-planar": dict(method="quadrature", law="wu"),
    "quadrature-rigid-full": dict(method="quadrature", kinematics="full"),
    "surrogate-rigid": dict(method="surrogate"),
    "surrogate-wu": dict(method="surrogate", law="wu"),
}
POINTS = list(itertools.product([0.0, 1e-6, 0.3, 2.9, 10.0, 300.0], [0.01, 0.5, 3.0]))
#: The Wu et al. planar quadrature's derivatives take two minutes to compile: the tests of it
#: run on one xdist worker, one after the other, and share its compiled programs (and `_phi`).
_WU_PLANAR = pytest.mark.xdist_group("second-derivatives-wu-planar")


@functools.cache
def _phi(name):
    """`phi'(x[0], x[1])` of a method of `METHODS` (or the series): one function per method,
    so that `_compiled` compiles its gradient once for all the tests of that method."""
    kw = dict(method="series") if name == "series" else METHODS[name]
    return lambda x: jaxbc.effective_specularity(x[0], x[1], **kw)


@pytest.mark.parametrize(
    "name",
    [
        pytest.param(n, marks=_WU_PLANAR) if n == "quadrature-wu-planar" else n
        for n in sorted(METHODS)
    ],
)
def test_second_derivatives_match_gradient_differences(name):
    """Regression (class 2): every method's Hessian in (r, k) is finite, symmetric and equal
    to central differences of its gradient to 1e-8 relative (quadrature's curvature at r = 0
    was 0; its full kinematics' was off by 17x, the series of I1e(z)/z lacking its z^2
    term)."""
    f = _phi(name)
    for r, k in POINTS:
        F, E = _gradient_differences(f, [r, k])
        for H in _both_hessians(f, [r, k]):
            _assert_close(H, F, E, (name, r, k))


@pytest.mark.parametrize("law", [jaxbc.RigidBody(0.3, 0.9), jaxbc.WuEtAl(0.3, 0.9)], ids=str)
def test_second_derivatives_wall_model(law):
    """Regression (class 2): a wall model's curvature at r = 0 (and elsewhere) equals the
    central differences of its gradient."""
    model = jaxbc.wall_model(law, rtol=1e-10)
    f = lambda x: model(x[0])  # noqa: E731
    for r in [0.0, 1e-6, 0.3, 2.9, 10.0, 300.0]:
        F, E = _gradient_differences(f, [r])
        for H in _both_hessians(f, [r]):
            _assert_close(H, F, E, (str(law), r))


_MAT = dict(rho_p=2500.0, alpha_max=0.65)


@pytest.mark.parametrize(
    "point,spin",
    [([0.5, 0.01, 0.0], False), ([0.0, 0.01, 0.3], True), ([0.0, 0.01, 0.0], True),
     ([0.5, 0.01, 0.3], False), ([0.5, 1e-4, 0.3], True)],
)  # fmt: skip
def test_second_derivatives_wall_stress(point, spin):
    """Regression (class 2): the Hessian of `collisional_wall_stress` in (u_slip, Theta, mu):
    at mu = 0 the mixed derivatives in (u, Theta) and mu were 0 one way and finite the other;
    at u_slip = 0 with spin `jacrev(jacfwd)` was NaN."""
    extra = dict(d_p=1e-3, dudn=50.0) if spin else {}

    def f(x):
        return jaxbc.collisional_wall_stress(x[0], x[1], 0.3, mu=x[2], e_w=0.9, **_MAT, **extra)

    one_sided = (2,) if point[2] == 0 else ()
    F, E = _gradient_differences(f, point, h=1e-4, one_sided=one_sided)
    for H in _both_hessians(f, point):
        _assert_close(H, F, E, point, tol=1e-7 if one_sided else TOL)


@pytest.mark.parametrize("theta", [1e-4, 1e-2, 1.0])
def test_second_derivatives_specularity(theta):
    """Regression (class 2): `specularity`'s Hessian in (u_slip, Theta, mu, e_w) was NaN at
    Theta = 1e-4."""

    def f(x):
        return jaxbc.specularity(x[0], x[1], mu=x[2], e_w=x[3])

    point = [0.5, theta, 0.3, 0.9]
    F, E = _gradient_differences(f, point, h=1e-4)
    for H in _both_hessians(f, point):
        _assert_close(H, F, E, point)


def _mp_erf_over_x(x):
    return mp.erf(x) / x if x != 0 else 2 / mp.sqrt(mp.pi)


@pytest.mark.parametrize("x", [1e-3, 1e-2, 0.3, 0.999, 1.0, 1.5, 5.9, 6.0, 10.0, 1e3])
def test_second_derivatives_erf_over_x_against_mpmath(x):
    """Regression (class 2, the series method and every method through E[sign w]/v): the
    derivatives of `erf(x)/x`, evaluated as the quotient for `|x| >= 1e-3`, lost `3 eps/x^2`
    (4e-10 relative at `x = 1e-3`; the series method's Hessian was asymmetric by that at
    `r = 1e-3`); the second derivative was NaN at `x = inf`."""
    f = jaxbc.special.erf_over_x
    with mp.workdps(40):
        ref1 = float(mp.diff(_mp_erf_over_x, mp.mpf(x)))
        ref2 = float(mp.diff(_mp_erf_over_x, mp.mpf(x), 2))
    d1 = float(jax.grad(f)(jnp.float64(x)))
    for d2 in (float(jax.grad(jax.grad(f))(jnp.float64(x))), float(jax.hessian(f)(jnp.float64(x)))):
        assert abs(d2 - ref2) <= 1e-13 * abs(ref2) + 1e-16, (x, d2, ref2)
    assert abs(d1 - ref1) <= 1e-14 * abs(ref1), (x, d1, ref1)
    for x_inf in (jnp.inf, -jnp.inf):
        assert float(jax.grad(jax.grad(f))(jnp.float64(x_inf))) == 0.0


SMALL_R = list(itertools.product([1e-4, 1e-3, 3e-3, 1e-2, 0.05, 0.14], [1e-3, 0.05, 0.5]))


@pytest.mark.parametrize("name", ["series", pytest.param("quadrature-wu-planar", marks=_WU_PLANAR)])
def test_second_derivatives_small_r(name):
    """Regression (class 2): at small `r` the Hessian of the series method (through
    `erf(x)/x`) and of the Wu et al. planar quadrature (its inner mean `M(v)/v` as a quotient,
    `3 eps/v^2` in the second derivative, and joined to its `v -> 0` limit by a quadratic below
    `v = 1e-3`) was asymmetric beyond 1e3 eps (8e4 eps at `r = 3e-3`, `k = 1e-4`): equal to
    Richardson differences of the gradient to 1e-8 and symmetric to 1e-10."""
    f = _phi(name)
    for r, k in SMALL_R:
        F, E = _gradient_differences(f, [r, k])  # steps of 1e-3: across r = 0 (even, smooth)
        for H in _both_hessians(f, [r, k]):
            _assert_close(H, F, E, (name, r, k))


@pytest.mark.parametrize("law", ["rigid", "wu"])
def test_second_derivatives_surrogate_large_r(law):
    """Regression (class 2): the surrogates' rational function overflowed float32 in its
    second derivatives at `r ~ 1e4..1e6` (the quotient rule's denominator squared, `zeta^10`):
    NaN. Float64 equals Richardson differences of the gradient to 1e-8 (`r <= 1e4`); float32
    is finite and within 1e-4 of float64 on the scale of each entry, `phi' / (s_i s_j)` with
    `s = (r, k)` (`d2/dk2` is a small correction to `phi'`, linear in `k` at large `r`)."""
    f = lambda x: jaxbc.effective_specularity(x[0], x[1], law=law, method="surrogate")  # noqa: E731
    for r, k in itertools.product([1e3, 1e4, 1e5, 1e6], [0.01, 0.5, 5.0]):
        if r <= 1e4:  # beyond, differences of d/dk (~ k/r) resolve d2/dk2 to ~1e-7 only
            F, E = _gradient_differences(f, [r, k])
            for H in _both_hessians(f, [r, k]):
                _assert_close(H, F, E, (law, r, k))
        H32 = np.asarray(jax.hessian(f)(jnp.asarray([r, k], jnp.float32)), np.float64)
        H64 = np.asarray(jax.hessian(f)(jnp.asarray([r, k], jnp.float64)))
        assert np.all(np.isfinite(H32)), (law, r, k, H32)
        scale = float(f(jnp.asarray([r, k], jnp.float64))) / np.outer([r, k], [r, k])
        assert np.all(np.abs(H32 - H64) <= 1e-4 * scale), (law, r, k, H32, H64)


def _mp_g0(alpha):
    return 1 / (1 - mp.cbrt(alpha / mp.mpf("0.65")))


@pytest.mark.parametrize("alpha", [1e-10, 1e-3, 0.1, 0.4, 0.6])
def test_second_derivatives_bagnold_g0(alpha):
    """Regression (class 5 with class 2): `d2 g0/dalpha2` against mpmath, and at `alpha = 0`
    its true value `-inf` (it was NaN from `jax.hessian`: `inf - inf` in the derivative of
    `g0^2/(3 x^(2/3) alpha_max)`); `d2 g0/dalpha_max2` is 0 there."""
    f = lambda a: jaxbc.bagnold_g0(a, 0.65)  # noqa: E731
    with mp.workdps(40):
        ref = float(mp.diff(_mp_g0, mp.mpf(alpha), 2))
    for d2 in (jax.hessian(f)(jnp.float64(alpha)), jax.jacrev(jax.jacfwd(f))(jnp.float64(alpha))):
        assert abs(float(d2) - ref) <= 1e-12 * abs(ref), (alpha, float(d2), ref)


def test_second_derivatives_bagnold_g0_at_0():
    """The true limits at `alpha = 0` (see the test above), in both dtypes, under `jit`."""
    for dt in (jnp.float64, jnp.float32):
        zero, am = jnp.zeros((), dt), jnp.asarray(0.65, dt)
        f = lambda a, am=am: jaxbc.bagnold_g0(a, am)  # noqa: E731
        for h in (jax.hessian(f), jax.jacrev(jax.jacfwd(f)), jax.jit(jax.hessian(f))):
            assert float(h(zero)) == -np.inf
        g = lambda m, a=zero: jaxbc.bagnold_g0(a, m)  # noqa: E731
        assert float(jax.hessian(g)(dt(0.65))) == 0.0
