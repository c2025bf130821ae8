"""phi' methods at the edges of their domain (issue 15, defects 2-7).

References are independent of the code under test: limits derived on paper (docs/model.md,
Sections 3.3, 4.4 and 10) evaluated in mpmath, and the mpmath evaluation of the integral
definition (tests/reference/rigid_planar.py).

* ``k -> inf`` (no collision slides): ``phi' -> g'(0)`` for every ``r``, both kinematics: 1/7
  for the rigid body, 0.094 (Eq. 21's linear coefficient) for Wu et al.; to first order
  ``phi' = (1/7)(1 - C(r)/k)`` for the rigid body, planar.
* ``v = sqrt3 r -> inf`` at fixed ``rho = v/k``: the spread of the tangential velocity drops
  out and ``phi' -> (2/7) (1/rho) int_0^inf N(t) t g(7 rho / t) dt`` (both kinematics).
* ``k -> 0``: ``phi' = (2k/7) E[s] / (sqrt(2 pi) v) (1 + O(k^2))``.
"""

from __future__ import annotations

import math
import warnings

import jax
import jax.numpy as jnp
import mpmath as mp
import numpy as np
import pytest

from jaxbc import effective_specularity
from jaxbc.methods import Fit
from tests.reference.rigid_planar import phi_prime as mp_rigid_planar

INF = math.inf
WU_C = (0.094, 0.0563, -0.0074)  # Eq. 21
WU_PSI_CRIT = 81.0 / 14.0  # Eq. 22-23, nu = 0.3
WU_BOUND = WU_C[0] - WU_C[1] ** 2 / (4 * WU_C[2])  # max of g(psi)/psi, 0.2011
QUAD_COMBOS = [("rigid", "planar"), ("wu", "planar"), ("rigid", "full"), ("wu", "full")]


def _es(r, k, **kw):
    return np.asarray(effective_specularity(r, k, **kw))


def _g_mp(law, psi):
    if law == "rigid":
        return min(psi / 7, mp.mpf(1))
    if psi >= WU_PSI_CRIT:
        return mp.mpf(1)
    c1, c2, c3 = (mp.mpf(c) for c in WU_C)
    return ((c3 * psi + c2) * psi + c1) * psi


def _big_v_limit(law, rho, dps=30):
    """``(2/7)(1/rho) int_0^inf N(t) t g(7 rho/t) dt`` (the ``v -> inf`` limit at ``v/k = rho``)."""
    with mp.workdps(dps):
        rho = mp.mpf(rho)
        n = lambda t: mp.exp(-t * t / 2) / mp.sqrt(2 * mp.pi)  # noqa: E731
        t_sat = 7 * rho / (7 if law == "rigid" else mp.mpf(WU_PSI_CRIT))
        val = mp.quad(lambda t: n(t) * t * _g_mp(law, 7 * rho / t), [0, t_sat, t_sat + 5, mp.inf])
        return float(2 * val / (7 * rho))


def _slide_limit(r, k, kinematics, dps=30):
    """All-sliding ``phi' = (2k/7) E[s] / (sqrt(2 pi) v)`` (docs/model.md, Section 3.3)."""
    with mp.workdps(dps):
        v = mp.sqrt(3) * mp.mpf(r)
        if v == 0:
            es_over_v = mp.sqrt(2 / mp.pi) if kinematics == "planar" else mp.sqrt(mp.pi / 8)
        elif kinematics == "planar":
            es_over_v = mp.erf(v / mp.sqrt(2)) / v
        else:
            x = v * v / 4
            es_over_v = mp.sqrt(mp.pi / 8) * mp.exp(-x) * (mp.besseli(0, x) + mp.besseli(1, x))
        return float(2 * mp.mpf(k) * es_over_v / (7 * mp.sqrt(2 * mp.pi)))


# --- defect 2: k = inf ---------------------------------------------------------------------


@pytest.mark.parametrize(
    "kw,limit",
    [
        ({"method": "exact"}, 1 / 7),
        ({"method": "quadrature"}, 1 / 7),
        ({"method": "quadrature", "kinematics": "full"}, 1 / 7),
        ({"method": "surrogate"}, 1 / 7),
        ({"method": "quadrature", "law": "wu"}, WU_C[0]),
        ({"method": "quadrature", "law": "wu", "kinematics": "full"}, WU_C[0]),
        ({"method": Fit(phi0=0.1)}, 0.1),  # Eq. 43 tends to its phi0
    ],
)
def test_k_inf_is_the_no_sliding_limit_for_every_method(kw, limit):
    r = np.array([0.0, 1e-300, 0.5, 10.0, 1e300, -3.0])
    np.testing.assert_allclose(_es(r, INF, **kw), limit, rtol=1e-15)
    jitted = jax.jit(lambda a: effective_specularity(a, INF, **kw))
    np.testing.assert_allclose(np.asarray(jitted(jnp.asarray(r))), limit, rtol=1e-15)
    # r = inf with k = inf has no limit (phi' depends on r/k there): NaN, never a number
    assert np.isnan(_es(INF, INF, **kw))
    # compiled (the eager path is the first call's; jit gives the same values)
    grad = jax.grad(lambda a, b: effective_specularity(a, b, **kw), argnums=(0, 1))
    grads = jax.jit(jax.vmap(grad))(jnp.asarray(r), jnp.full(r.shape, INF))
    for gr in grads:  # the limit is constant in r and k
        np.testing.assert_array_equal(np.asarray(gr), 0.0)


def test_k_inf_approached_at_rate_one_over_k():
    # phi' = (1/7)(1 - C(r)/k) + O(k^-2), C from docs/model.md Section 4.4 (mpmath)
    for r in (0.0, 0.7, 3.0):
        x = mp.sqrt(mp.mpf(1.5)) * r
        if r == 0:
            c = 2 / mp.pi
        else:
            c = x * mp.erf(x) / mp.sqrt(mp.pi) + mp.erf(x) / (2 * mp.sqrt(mp.pi) * x)
            c += mp.exp(-x * x) / mp.pi
        for k in (1e6, 1e9):
            ref = float((1 - c / k) / 7)
            assert _es(r, k) == pytest.approx(ref, rel=4e-16 + 10 / k**2)
            got = _es(r, k, method="quadrature")
            assert got == pytest.approx(ref, rel=1e-13 + 10 / k**2)


def test_k_inf_through_a_law_with_infinite_mu():
    from jaxbc import RigidBody, WuEtAl

    assert float(effective_specularity(0.3, law=RigidBody(INF, 0.9))) == pytest.approx(1 / 7)
    assert float(effective_specularity(0.3, law=WuEtAl(INF, 0.9))) == pytest.approx(WU_C[0])


def test_k_1e300_does_not_overflow_to_a_wrong_value():
    # (1, 1e300): 1/7 to rounding; r = k = 1e300: the large-v limit at rho = sqrt3
    assert _es(1.0, 1e300) == pytest.approx(1 / 7, rel=1e-15)
    assert _es(1.0, 1e300, method="quadrature") == pytest.approx(1 / 7, rel=1e-15)
    ref = _big_v_limit("rigid", math.sqrt(3.0))
    assert ref == pytest.approx(0.0630194994, rel=1e-9)  # the value quoted in issue 15
    for r in (1e300, 1.7e308):
        assert _es(r, r) == pytest.approx(ref, rel=1e-14)
        assert _es(r, r, method="quadrature") == pytest.approx(ref, rel=1e-12)


# --- defect 3: bounds ----------------------------------------------------------------------


def test_surrogate_stays_within_bounds():
    r = np.concatenate([[0.0], np.logspace(-6, 6, 61)])
    for k in (1.0, 100.0, 1000.0, 1e5, 1e15, 1e300, 1.7e308):
        got = _es(r, k, method="surrogate")
        assert np.all((got >= 0) & (got <= 1 / 7)), (k, got.max() * 7 - 1)
    for k in (0.5, 5.0, 10.0):
        got = _es(r, k, method="surrogate", law="wu")
        assert np.all((got >= 0) & (got <= WU_BOUND))
    # the value of issue 15 (0.142953 > 1/7 before)
    assert _es(0.0, 1000.0, method="surrogate") <= 1 / 7


def test_wu_bound_is_above_its_no_sliding_limit():
    # the Wu law gives more than g'(0) = 0.094 at finite k, but never more than max g/psi
    phi = _es(np.array([0.0, 0.5]), 5.0, law="wu", method="quadrature")
    assert np.all(phi > WU_C[0]) and np.all(phi < WU_BOUND)


# --- defect 4: quadrature at huge r ---------------------------------------------------------


@pytest.mark.parametrize("law,kin", QUAD_COMBOS)
def test_quadrature_at_huge_r_every_law_and_kinematics(law, kin):
    f = jax.jit(lambda a, b: effective_specularity(a, b, law=law, kinematics=kin))
    for r in (1e10, 1e150, 1e300):
        for rho in (0.1, 1.0, 3.0, 30.0):
            k = math.sqrt(3.0) * r / rho
            ref = _big_v_limit(law, rho)
            assert float(f(r, k)) == pytest.approx(ref, rel=2e-11), (r, rho)
        # k = 1: all sliding, the asymptote 2k/(7 sqrt(6 pi) r)
        ref = 2.0 / (7.0 * math.sqrt(6 * math.pi) * r)
        assert float(f(r, 1.0)) == pytest.approx(ref, rel=1e-13)


def test_quadrature_huge_r_value_of_issue_15():
    ref = 2.0 / (7.0 * math.sqrt(6 * math.pi) * 1e150)  # 6.58e-152 (1.14e-151 before)
    assert _es(1e150, 1.0, method="quadrature") == pytest.approx(ref, rel=1e-14)
    assert _es(1e300, 1.0, method="quadrature") == pytest.approx(ref * 1e-150, rel=1e-14)


# --- defect 5: quadrature at small k -------------------------------------------------------


@pytest.mark.parametrize("law,kin", QUAD_COMBOS)
def test_quadrature_small_k_relative_accuracy_and_sign(law, kin):
    f = jax.jit(lambda a, b: effective_specularity(a, b, law=law, kinematics=kin))
    for r in (0.0, 0.3, 1.0, 3.0, 30.0):
        for k in (1e-10, 1e-15, 1e-18, 1e-300):
            ref = _slide_limit(r, k, kin)  # O(k^2) relative: exact to rounding here
            got = float(f(r, k))
            assert got > 0
            assert got == pytest.approx(ref, rel=5e-15), (r, k)


def test_quadrature_small_k_rigid_planar_vs_mpmath():
    # between the all-sliding limit and k ~ 1: the integral definition in 40-digit mpmath
    for r in (0.0, 0.3, 1.0, 3.0):
        for k in (1e-8, 1e-6, 1e-4, 1e-2):
            ref = float(mp_rigid_planar(r, k, derivatives=False)[0])
            assert _es(r, k, method="quadrature") == pytest.approx(ref, rel=1e-13), (r, k)


def test_quadrature_small_k_value_of_issue_15():
    # -2.9e-19 before; the true value 6.03e-20
    ref = _slide_limit(1.0, 1e-18, "planar")
    assert _es(1.0, 1e-18, method="quadrature") == pytest.approx(ref, rel=4e-16)


# --- defect 6: exact at tiny k -------------------------------------------------------------


def test_exact_tiny_k_no_underflow():
    for r in (0.0, 0.5, 1.0, 2.9, 5.0, 100.0):
        for k in (1e-9, 1e-12, 1e-18, 1e-100, 1e-300):
            ref = _slide_limit(r, k, "planar")
            assert _es(r, k) == pytest.approx(ref, rel=5e-16), (r, k)
    # float32: 0 before at r = 2.9, k = 1e-8 (true 2.27e-10); down to k = 1e-36
    for r in (0.5, 2.9, 3.9, 5.0):
        for k in (1e-8, 1e-20, 1e-36):
            ref = _slide_limit(r, k, "planar")
            got = effective_specularity(jnp.float32(r), jnp.float32(k))
            assert got.dtype == jnp.float32
            assert float(got) == pytest.approx(ref, rel=1e-6), (r, k)


def test_exact_tiny_k_partials():
    # d/dk at k -> 0 is E[s]/(...) (the limit's slope); d/dr that of k times it
    from jaxbc.exact import phi_prime_exact_and_partials

    for r in (0.0, 1.0, 4.0):
        for k in (0.0, 1e-18, 1e-300):
            _, pr, pk = (float(x) for x in phi_prime_exact_and_partials(r, k))
            assert pk == pytest.approx(_slide_limit(r, 1.0, "planar"), rel=1e-15)
            h = 1e-6
            slope = _slide_limit(r + h, 1.0, "planar") - _slide_limit(r - h, 1.0, "planar")
            assert pr == pytest.approx(k * slope / (2 * h), rel=1e-6, abs=1e-320)


# --- defect 7: series at large r -----------------------------------------------------------


def test_series_finite_at_large_r():
    # Eq. 42 tends to the all-sliding asymptote 2k/(7 sqrt(6 pi) r) (its Gaussian terms vanish)
    g = jax.grad(lambda a, b: effective_specularity(a, b, method="series"), argnums=(0, 1))
    for r in (1e20, 1e100, 1e200, 1e300):
        for k in (1e-3, 0.5, 0.99):
            ref = 2 * k / (7 * math.sqrt(6 * math.pi) * r)
            assert _es(r, k, method="series") == pytest.approx(ref, rel=1e-14)
            dr, dk = (float(x) for x in g(r, k))
            assert dr == pytest.approx(-ref / r, rel=1e-12, abs=1e-320)
            assert dk == pytest.approx(ref / k, rel=1e-12)


# --- every method at the edges -------------------------------------------------------------

ALL = [
    ("exact", "rigid", "planar", INF),
    ("quadrature", "rigid", "planar", INF),
    ("quadrature", "wu", "planar", INF),
    ("quadrature", "rigid", "full", INF),
    ("quadrature", "wu", "full", INF),
    ("surrogate", "rigid", "planar", INF),
    ("surrogate", "wu", "planar", 10.0),
    ("fit", "rigid", "planar", 10.0),
    ("series", "rigid", "planar", 0.99),
]


@pytest.mark.parametrize("dtype", [jnp.float64, jnp.float32])
@pytest.mark.parametrize("method,law,kin,k_max", ALL)
def test_every_method_at_the_edges(method, law, kin, k_max, dtype):
    """0, subnormal, tiny, 1e300, max, inf in r and k: finite, in [0, bound], jit = eager,
    finite d/dr and d/dk, d/dr = 0 at r = 0, even in r; NaN in gives NaN, inf with inf NaN."""
    fi = jnp.finfo(dtype)
    big = [1e30, float(fi.max)] + ([1e300] if dtype == jnp.float64 else [])
    rs = [0.0, float(fi.smallest_subnormal), float(fi.tiny), 1e-8, 0.3, 2.9, 1e4, *big, INF]
    ks = [0.0, float(fi.smallest_subnormal), float(fi.tiny), 1e-20, 1e-3, 0.5, 0.99, 5.0]
    ks += [1e3, 1e8, *big, INF]
    ks = [k for k in ks if k <= k_max]
    R, K = (np.asarray(a, dtype).ravel() for a in np.meshgrid(rs, ks))
    f = lambda a, b: effective_specularity(a, b, law=law, kinematics=kin, method=method)  # noqa: E731
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        jitted = np.asarray(jax.jit(f)(R, K))
        eager = np.asarray(f(R, K))
        mirrored = np.asarray(jax.jit(f)(-R, K))
        dr, dk = (
            np.asarray(x)
            for x in jax.jit(jax.vmap(jax.grad(f, argnums=(0, 1))))(jnp.asarray(R), jnp.asarray(K))
        )
    bound = WU_BOUND if law == "wu" else 1 / 7
    both_inf = np.isinf(R) & np.isinf(K)
    assert np.all(np.isnan(jitted[both_inf]))
    ok = ~both_inf
    v = jitted[ok]
    assert np.all(np.isfinite(v) & (v >= 0) & (v <= bound * (1 + 4 * fi.eps))), (R[ok], K[ok], v)
    np.testing.assert_allclose(eager[ok], v, rtol=1e-6 if dtype == jnp.float32 else 1e-13)
    np.testing.assert_array_equal(mirrored[ok], v)
    assert np.all(np.isfinite(dr[ok]) & np.isfinite(dk[ok]))
    assert np.all(dr[R == 0] == 0)
    assert np.all(jitted[ok & (K == 0)] == 0)  # k = 0 is the frictionless wall
    # NaN in, NaN out: (r, k) = (NaN, 0.5) and (1, NaN), in the grid's compiled program
    r_nan, k_nan = R.copy(), K.copy()
    r_nan[:2], k_nan[:2] = (np.nan, 1.0), (0.5, np.nan)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        assert np.all(np.isnan(np.asarray(jax.jit(f)(r_nan, k_nan))[:2]))


@pytest.mark.parametrize("method,law,kin", [(m, a, b) for m, a, b, _ in ALL])
def test_k_zero_slope_is_the_all_sliding_limit(method, law, kin):
    # d phi'/dk at k = 0 = (2/7) E[s]/(sqrt(2 pi) v) for the physical methods; Eq. 42 and 43
    # share it (both start from the all-sliding term; MFiX's phi0 = 2k/(7 pi) below k = 0.2)
    g = jax.grad(
        lambda a, b: effective_specularity(a, b, law=law, kinematics=kin, method=method), argnums=1
    )
    for r in (0.0, 0.4, 2.0):
        got = float(g(r, 0.0))
        ref = _slide_limit(r, 1.0, kin)
        if method == "fit" and r > 0:
            ref = 2 / (7 * math.sqrt(6 * math.pi) * r)  # Eq. 43's sliding branch
        if method == "fit" and r == 0:
            ref = 0.09094568176225006  # MFiX's slope of phi'_0 below k = 0.2 (docs/model.md)
        if method == "surrogate":
            assert got == pytest.approx(ref, rel=2e-3)
        else:
            assert got == pytest.approx(ref, rel=1e-12), (r, got, ref)


def test_monte_carlo_k_inf_is_the_no_sliding_limit():
    from jaxbc import MonteCarlo

    mc = MonteCarlo(jax.random.PRNGKey(0), n_samples=1000)
    for law, limit in (("rigid", 1 / 7), ("wu", WU_C[0])):
        for kin in ("planar", "full"):
            est, err = mc.estimate(0.8, INF, law=law, kinematics=kin)
            assert float(est) == pytest.approx(limit, rel=1e-15) and float(err) == 0.0
    est, err = mc.estimate(INF, INF)
    assert np.isnan(float(est)) and np.isnan(float(err))


@pytest.mark.parametrize("law,kin", QUAD_COMBOS)
def test_quadrature_gradients_at_huge_r_and_tiny_k(law, kin):
    # derivatives of the limits: the asymptote 2k/(7 sqrt(6 pi) r) at huge r (k = 1), and the
    # all-sliding value (linear in k) at tiny k
    g = jax.jit(
        jax.grad(
            lambda a, b: effective_specularity(a, b, law=law, kinematics=kin, method="quadrature"),
            argnums=(0, 1),
        )
    )
    for r in (1e20, 1e150):
        ref = 2.0 / (7.0 * math.sqrt(6 * math.pi) * r)
        dr, dk = (float(x) for x in g(r, 1.0))
        assert dr == pytest.approx(-ref / r, rel=1e-10)
        assert dk == pytest.approx(ref, rel=1e-10)
    for r in (0.5, 2.0):
        dr, dk = (float(x) for x in g(r, 1e-12))
        h = 1e-5
        slope = (_slide_limit(r + h, 1.0, kin) - _slide_limit(r - h, 1.0, kin)) / (2 * h)
        assert dk == pytest.approx(_slide_limit(r, 1.0, kin), rel=1e-13)
        assert dr == pytest.approx(1e-12 * slope, rel=1e-8)


@pytest.mark.parametrize("law,kin", QUAD_COMBOS)
def test_quadrature_float32_d_dr_not_flushed_to_zero_at_huge_r(law, kin):
    # issue 15 property run: at r = 1.4e15, k = 0.003 (float32) d phi'/dr was 0, the chain rule
    # of the large-v rescaling k -> k v_max/v passing a subnormal. All collisions slide there:
    # phi' = 2k/(7 sqrt(6 pi) r) (docs/model.md, Section 4.4), so d phi'/dr = -phi'/r.
    g = jax.jit(
        jax.grad(
            lambda a, b: effective_specularity(a, b, law=law, kinematics=kin, method="quadrature"),
            argnums=(0, 1),
        )
    )
    for r, k in ((1.4377128e15, 0.0030521099), (7.0357126e8, 1e-15), (1e6, 1.0)):
        r32, k32 = np.float32(r), np.float32(k)
        ref = 2.0 * float(k32) / (7.0 * math.sqrt(6 * math.pi) * float(r32))
        dr, dk = (float(x) for x in g(r32, k32))
        assert dr == pytest.approx(-ref / float(r32), rel=1e-5)
        assert dk == pytest.approx(ref / float(k32), rel=1e-5)


@pytest.mark.parametrize("law,kin", QUAD_COMBOS)
def test_monte_carlo_tiny_r_is_not_zero_plus_minus_zero(law, kin):
    # issue 15 property run: at r = 2.6e-79 (and 5e-17, k = 10) the antithetic pair cancelled to
    # rounding, giving 0 +- 0 (12 standard errors off at r = 5e-17). Reference: r -> 0 of the
    # quadrature (the k -> inf limit g'(0) at k = 1e38, docs/model.md, Section 4.4).
    from jaxbc import MonteCarlo

    for i, (r, k) in enumerate(((2.57e-79, 1.0), (5e-17, 10.0), (1e-150, 1e38), (1e-300, 1e-300))):
        mc = MonteCarlo(jax.random.key(i), n_samples=20_000)
        est, se = mc.estimate(r, k, law=law, kinematics=kin)
        est, se = float(est), float(se)
        ref = float(_es(0.0, k, law=law, kinematics=kin, method="quadrature"))
        assert se > 0.0
        assert abs(est - ref) <= 6.0 * se


def test_erfc_pieces_float32_exp_of_w_squared_not_rounded():
    # issue 15 property run: float32 w*w rounding gave erfc 1.8e-6 off at w = 5.9 (relative
    # error ~eps w^2). Reference: SciPy's erfc and exp in float64 at the same float32 w.
    from scipy.special import erfc

    from jaxbc._src.methods.special import erfc_pieces

    w = np.array([4.161806, 5.909, 5.9548454, 6.5, 1.0, 2.5], np.float32)
    gauss, e = (np.asarray(a, np.float64) for a in jax.jit(erfc_pieces)(jnp.asarray(w)))
    wd = w.astype(np.float64)
    np.testing.assert_allclose(gauss, np.exp(-wd * wd), rtol=2e-7)
    np.testing.assert_allclose(e, erfc(wd), rtol=5e-7)
