"""Exact rigid-body, planar phi' against the integral definition (mpmath) and derived limits."""

import json
import math
import pathlib

import jax
import jax.numpy as jnp
import mpmath as mp
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.special import owens_t

import jaxbc
from tests.reference.rigid_planar import phi_prime as reference

DATA = json.loads(
    (pathlib.Path(jaxbc.__file__).parent / "data" / "rigid_planar_reference.json").read_text()
)
ROWS = DATA["rows"]
R = np.array([float(row["r"]) for row in ROWS])
K = np.array([float(row["k"]) for row in ROWS])
PHI = np.array([float(row["phi"]) for row in ROWS])
DR = np.array([float(row["dphi_dr"]) for row in ROWS])
DK = np.array([float(row["dphi_dk"]) for row in ROWS])

phi_exact = jaxbc.exact.phi_prime_exact
grad_rk = jax.jit(jax.vmap(jax.grad(phi_exact, argnums=(0, 1))))


def test_reference_table_spot_check():
    """The stored table is what the integral definition gives (recomputed live, 3 points)."""
    for i in (7, 95, 170):
        val, dr, dk = reference(ROWS[i]["r"], ROWS[i]["k"], dps=30)
        assert float(val) == pytest.approx(PHI[i], rel=1e-15)
        assert float(dr) == pytest.approx(DR[i], rel=1e-15, abs=1e-300)
        assert float(dk) == pytest.approx(DK[i], rel=1e-15)


def test_values_within_1e13_of_integral_definition():
    got = np.asarray(phi_exact(R, K))
    rel = np.abs(got / PHI - 1)
    assert rel.max() < 1e-13, (R[rel.argmax()], K[rel.argmax()], rel.max())


def test_gradients_within_1e10_of_high_precision():
    gr, gk = (np.asarray(g) for g in grad_rk(jnp.asarray(R), jnp.asarray(K)))
    at0 = R == 0
    assert np.all(gr[at0] == 0.0)  # d phi'/dr = 0 at r = 0
    rel_r = np.abs(gr[~at0] - DR[~at0]) / np.abs(DR[~at0])
    rel_k = np.abs(gk - DK) / np.abs(DK)
    assert rel_r.max() < 1e-10
    assert rel_k.max() < 1e-10


def test_float32_accuracy_and_no_overflow():
    m = (R <= 100) & (K >= 0.01) & (K <= 100)
    got = np.asarray(phi_exact(jnp.asarray(R[m], jnp.float32), jnp.asarray(K[m], jnp.float32)))
    assert got.dtype == np.float32
    assert np.max(np.abs(got / PHI[m] - 1)) < 1e-5


@pytest.mark.parametrize("dtype", [jnp.float32, jnp.float64])
def test_finite_everywhere_values_and_gradients(dtype):
    big = float(jnp.finfo(dtype).max)
    tiny = float(jnp.finfo(dtype).tiny)
    pts = [0.0, tiny, 1e-30, 1e-8, 0.5, 1.0, 1.2247, 5.3, 6.5, 1e4, 1e30, big / 10, big]
    r, k = np.meshgrid(pts, pts)
    r = jnp.asarray(r.ravel(), dtype)
    k = jnp.asarray(k.ravel(), dtype)
    val = phi_exact(r, k)
    gr, gk = grad_rk(r, k)
    for a in (val, gr, gk):
        assert a.dtype == dtype
        assert bool(jnp.all(jnp.isfinite(a)))
    assert bool(jnp.all((val >= 0) & (val <= 1 / 7 * (1 + 1e-6))))


def test_infinite_r_gives_zero_and_nan_propagates():
    out = phi_exact(
        jnp.array([jnp.inf, -jnp.inf, jnp.nan, 1.0]), jnp.array([1.0, 3.0, 1.0, jnp.nan])
    )
    assert out[0] == 0 and out[1] == 0
    assert bool(jnp.isnan(out[2])) and bool(jnp.isnan(out[3]))


def test_limits_derived_on_paper():
    k = np.array([1e-4, 0.1, 1.0, 7.0, 1e3, 1e8, 1e300])
    # r = 0: 2 atan(k)/(7 pi), which tends to 1/7 (no sliding) as k -> inf.
    np.testing.assert_allclose(phi_exact(0.0, k), 2 * np.arctan(k) / (7 * np.pi), rtol=1e-14)
    # r -> inf (all sliding, Eq. 43 second branch): 2k / (7 sqrt(6 pi) r).
    kk = np.array([1e-3, 0.5, 3.0, 50.0])
    np.testing.assert_allclose(
        phi_exact(1e4, kk), 2 * kk / (7 * math.sqrt(6 * math.pi) * 1e4), rtol=1e-12
    )
    # k -> 0: phi' ~ k * (its r-dependent slope), i.e. phi'/k converges.
    a, b = np.asarray(phi_exact(0.7, np.array([1e-6, 1e-7]))) / np.array([1e-6, 1e-7])
    assert a == pytest.approx(b, rel=1e-5)


def test_derivative_identity_with_owens_t():
    """d(v phi')/dv = (4/7) T(c v, k) (docs/model.md), with T from scipy.special.owens_t."""
    rs = np.array([0.05, 0.3, 1.0, 2.5, 6.0])
    ks = np.array([0.2, 1.0, 4.0, 20.0])
    r, k = (a.ravel() for a in np.meshgrid(rs, ks))
    v = math.sqrt(3) * r
    c = 1 / np.sqrt(1 + k * k)
    phi = np.asarray(phi_exact(r, k))
    dphi_dr = np.asarray(grad_rk(jnp.asarray(r), jnp.asarray(k))[0])
    lhs = phi + v * dphi_dr / math.sqrt(3)  # d(v phi')/dv = phi' + v dphi'/dv
    np.testing.assert_allclose(lhs, 4 / 7 * owens_t(c * v, k), rtol=1e-12, atol=1e-17)


_props = jax.jit(phi_exact)


@settings(max_examples=25, deadline=None)
@given(
    r=st.floats(0, 200, allow_subnormal=False),
    dr=st.floats(1e-3, 5),
    k=st.floats(1e-3, 500),
    dk=st.floats(1e-3, 5),
)
def test_properties_even_monotone_bounded(r, dr, k, dk):
    p, p_neg, p_dr, p_dk = np.asarray(
        _props(jnp.array([r, -r, r + dr, r]), jnp.array([k, k, k, k + dk]))
    )
    assert p_neg == p
    assert 0 <= p <= 1 / 7
    assert p_dr <= p * (1 + 1e-14)  # decreasing in |r|
    assert p_dk >= p * (1 - 1e-14)  # increasing in k


def test_properties_on_a_dense_grid():
    r = np.linspace(0, 12, 600)
    k = np.geomspace(1e-3, 1e3, 400)
    phi = np.asarray(phi_exact(r[None, :], k[:, None]))
    assert np.all(np.diff(phi, axis=1) <= 1e-16)  # decreasing in r
    assert np.all(np.diff(phi, axis=0) >= -1e-16)  # increasing in k
    assert np.all((phi >= 0) & (phi <= 1 / 7))


def test_mpmath_live_random_points():
    """A few points off the table, against the integral definition evaluated now."""
    rng = np.random.default_rng(7)
    for _ in range(3):
        r = float(10 ** rng.uniform(-3, 2))
        k = float(10 ** rng.uniform(-2, 2.5))
        val = float(reference(mp.mpf(r), mp.mpf(k), dps=25)[0])
        assert float(phi_exact(r, k)) == pytest.approx(val, rel=1e-13)


def test_float32_dense_against_validated_float64():
    """float32 on a dense random set; the float64 values are the reference (validated above)."""
    rng = np.random.default_rng(3)
    r = np.concatenate([rng.uniform(0, 3, 3000), 10 ** rng.uniform(-6, 2, 3000), [0.0, 100.0]])
    k = np.concatenate([10 ** rng.uniform(-2, 2, 6000), [0.01, 100.0]])
    ref = np.asarray(phi_exact(r, k))
    got = np.asarray(phi_exact(jnp.asarray(r, jnp.float32), jnp.asarray(k, jnp.float32)))
    # compare at the float32-rounded inputs, so only the evaluation error is measured
    ref32 = np.asarray(
        phi_exact(r.astype(np.float32).astype(float), k.astype(np.float32).astype(float))
    )
    assert np.max(np.abs(got / ref32 - 1)) < 1e-5
    assert np.max(np.abs(got / ref - 1)) < 1e-5


@pytest.mark.parametrize("k", [0.05, 2.0, 1000.0])
def test_split_points_of_the_evaluation(k):
    """Where the evaluation switches pieces (w = 1 and w = 6.5 at either end of the range).

    ``x = sqrt(3/2) r`` is the largest and ``z = x / sqrt(1+k^2)`` the smallest ``w``; inputs one
    ulp either side of each switch must agree with the integral definition.
    """
    hyp = math.hypot(1.0, k)
    xs = []
    for w in (1.0, 6.5):
        for x in (w, w * hyp):
            xs += [x * (1 - 1e-15), x * (1 + 1e-15), x * (1 + 1e-6)]
    r = np.array(xs) / math.sqrt(1.5)
    got = np.asarray(phi_exact(r, k))
    ref = np.array([float(reference(ri, k, dps=20)[0]) for ri in r])
    assert np.max(np.abs(got / ref - 1)) < 1e-14
