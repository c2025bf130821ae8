"""Wall models (jaxbc.wall_model) against independent references, and their JAX behaviour.

References: mpmath (tests/reference/rigid_planar.py) for the rigid body with the planar step,
jaxbc/data/law_reference.json (mpmath, scripts/make_law_reference.py) for the Wu et al. law and
the full kinematics. A model's error against the truth is at most its certified error (against
the accurate method) plus the accurate method's own error, the floor of ``FLOORS``.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from jaxbc import WallModel, wall_model
from jaxbc._src.methods.wall_model import FLOORS
from jaxbc.collision import RigidBody, WuEtAl
from jaxbc.exact import phi_prime_exact
from jaxbc.quadrature import phi_prime_quadrature
from tests.reference.rigid_planar import phi_prime as mp_rigid_planar

REF = json.loads((Path(__file__).parents[1] / "jaxbc" / "data" / "law_reference.json").read_text())
C1 = 2.0 / (7.0 * math.sqrt(6.0 * math.pi))  # phi' r / k as r -> inf


def _law(name, k, e=1.0):
    """A law with ``k = (7/2) mu (1 + e)``."""
    mu = k / (3.5 * (1.0 + e))
    return (RigidBody if name == "rigid" else WuEtAl)(mu, e)


@pytest.fixture(scope="module")
def rigid():
    return wall_model(_law("rigid", 2.1), rtol=1e-13)


def test_rigid_planar_against_mpmath(rigid):
    assert isinstance(rigid, WallModel)
    cert = float(rigid.max_rel_error)
    assert 0.0 < cert <= 1e-13
    r = np.array([0.0, 0.3, 2.0, 8.0, 1e3])
    ref = np.array(
        [float(mp_rigid_planar(x, float(rigid.law.k), dps=20, derivatives=False)[0]) for x in r]
    )
    err = np.max(np.abs(np.asarray(rigid(r)) / ref - 1.0))
    assert err <= cert + FLOORS["exact"]
    # and the far tail is 2k/(7 sqrt(6 pi) r)
    big = np.array([1e9, 1e15, 1e100])
    np.testing.assert_allclose(rigid(big) * big, C1 * float(rigid.law.k), rtol=1e-14)


@pytest.mark.parametrize("law_name,kin", [("wu", "planar"), ("rigid", "full"), ("wu", "full")])
def test_laws_against_mpmath_table(law_name, kin):
    rows = [x for x in REF["values"] if x["law"] == law_name and x["kinematics"] == kin]
    for k in ("0.4", "2.5"):
        sub = [x for x in rows if x["k"] == k]
        r = np.array([float(x["r"]) for x in sub])
        ref = np.array([float(x["phi"]) for x in sub])
        model = wall_model(_law(law_name, float(k)), kinematics=kin, rtol=1e-10)
        cert = float(model.max_rel_error)
        assert 0.0 < cert <= 1e-10
        err = np.max(np.abs(np.asarray(model(r)) / ref - 1.0))
        assert err <= cert + FLOORS["known"], (k, err, cert)


def test_full_kinematics_tail_constant():
    """Full kinematics: phi' r -> the planar constant times E[w_1/|w|] = 1 - 1/(2 v^2) - ..."""
    model = wall_model(_law("rigid", 2.5), kinematics="full", rtol=1e-10)
    r = np.array([1e4, 1e6, 1e10])
    v2 = 3.0 * r * r
    expected = C1 * 2.5 * (1.0 - 1.0 / (2.0 * v2) - 3.0 / (8.0 * v2 * v2))
    np.testing.assert_allclose(model(r) * r, expected, rtol=1e-11)


def test_even_inf_nan_broadcast(rigid):
    r = jnp.array([[0.0, 0.5, 3.0, 40.0, 1e8]])
    np.testing.assert_array_equal(rigid(r), rigid(-r))
    assert rigid(r).shape == (1, 5)
    assert rigid(jnp.ones((2, 3))).shape == (2, 3)
    out = rigid(jnp.array([jnp.inf, -jnp.inf, jnp.nan]))
    assert out[0] == 0.0 and out[1] == 0.0 and jnp.isnan(out[2])
    assert float(rigid(0.0)) == pytest.approx(2 * math.atan(2.1) / (7 * math.pi), rel=1e-14)


def test_float32_follows_dtype(rigid):
    r = np.concatenate([[0.0], np.logspace(-4, 6, 100)])
    f64 = np.asarray(rigid(r))
    f32 = rigid(r.astype(np.float32))
    assert f32.dtype == jnp.float32
    np.testing.assert_allclose(np.asarray(f32, np.float64), f64, rtol=2e-6)
    d64 = np.asarray(jax.vmap(jax.grad(rigid))(r))
    d32 = np.asarray(jax.vmap(jax.grad(rigid))(r.astype(np.float32)), np.float64)
    np.testing.assert_allclose(d32, d64, rtol=2e-6, atol=2e-6 * np.max(np.abs(d64)))


@pytest.mark.parametrize("dtype", [jnp.float32, jnp.float64])
def test_gradients_finite(rigid, dtype):
    big = float(jnp.finfo(dtype).max)
    r = jnp.array([0.0, -0.0, 1e-30, 1.0, 1e6, big, -big, jnp.inf, -jnp.inf], dtype)
    g = jax.vmap(jax.grad(rigid))(r)
    assert bool(jnp.all(jnp.isfinite(g)))
    assert float(g[0]) == 0.0 and float(g[-1]) == 0.0
    v = rigid(r)
    assert bool(jnp.all(jnp.isfinite(v)))


def test_derivative_against_exact(rigid):
    r = jnp.array([-3.0, 0.1, 0.7, 1.9, 5.0, 60.0])
    k = rigid.law.k
    d_ref = jax.vmap(jax.grad(lambda x: phi_prime_exact(x, k)))(r)
    d = jax.vmap(jax.grad(rigid))(r)
    np.testing.assert_allclose(d, d_ref, rtol=1e-11)
    val, dd = rigid.value_and_derivative(r)
    np.testing.assert_allclose(val, rigid(r), rtol=1e-15)
    np.testing.assert_allclose(dd, d, rtol=1e-14)


def test_derivative_in_the_piece_ends_against_central_differences():
    """The Moebius pieces' hand-written d/d s_top (through the ends r_p and the maps g_p, h_p)
    against central differences of the model at fixed coefficients, in every piece and the
    tail (jvp and reverse mode)."""
    import dataclasses

    m = wall_model(_law("rigid", 30.0), rtol=1e-10)
    s0 = float(m.s_top)
    ends = np.sinh(np.arange(1, m.pieces + 1) * s0 / m.pieces)
    mid = np.concatenate([[0.5 * ends[0]], np.sqrt(ends[:-1] * ends[1:]), [2.0 * ends[-1]]])
    r = jnp.asarray(np.concatenate([-mid[:1], mid]))

    def f(s):
        return dataclasses.replace(m, s_top=s)(r)

    h = 1e-6
    fd = (f(jnp.asarray(s0 + h)) - f(jnp.asarray(s0 - h))) / (2 * h)
    _, jv = jax.jvp(f, (jnp.asarray(s0),), (jnp.asarray(1.0),))
    np.testing.assert_allclose(jv, fd, rtol=1e-6, atol=1e-9)
    g = jax.vmap(jax.grad(lambda s, x: dataclasses.replace(m, s_top=s)(x)), (None, 0))(
        jnp.asarray(s0), r
    )
    np.testing.assert_allclose(g, jv, rtol=1e-13, atol=1e-16)
    assert float(jnp.max(jnp.abs(jv[:-1]))) > 1e-4  # the inner pieces do depend on s_top
    assert float(jv[-1]) == 0.0  # the tail does not


def test_jit_vmap(rigid):
    r = jnp.linspace(-5.0, 5.0, 11)
    np.testing.assert_allclose(jax.jit(rigid)(r), rigid(r), rtol=1e-15)
    np.testing.assert_allclose(jax.vmap(rigid)(r), rigid(r), rtol=1e-15)
    # the model is a pytree: it passes through jit as an argument
    np.testing.assert_allclose(jax.jit(lambda m, x: m(x))(rigid, r), rigid(r), rtol=1e-15)


def test_d_mu_rigid_planar_against_exact():
    """d model(r)/d mu through the traced build (reverse mode, what an inverse problem uses)
    equals the exact method's d/d mu."""
    r = jnp.array([0.0, 0.4, 1.3, 3.0, 9.0, 200.0])
    e = 0.8

    def model(mu):
        return wall_model(RigidBody(mu, e), rtol=1e-12)(r)

    def exact(mu):
        return phi_prime_exact(r, 3.5 * mu * (1.0 + e))

    got = jax.jit(jax.jacrev(model))(0.35)
    ref = jax.jit(jax.jacfwd(exact))(0.35)
    np.testing.assert_allclose(got, ref, rtol=1e-7)


def test_d_mu_d_nu_wu_planar_against_quadrature():
    """Forward mode along (d mu, d nu) = (1, 1e-2) against the quadrature's own derivative."""
    r = jnp.array([0.0, 0.5, 2.0, 7.0])
    tangent = (1.0, 1e-2)

    def model(mu, nu):
        return wall_model(WuEtAl(mu, 0.9, nu), rtol=1e-10)(r)

    def quad(mu, nu):
        return phi_prime_quadrature(r, law=WuEtAl(mu, 0.9, nu), nodes=24)

    got = jax.jit(lambda a, b: jax.jvp(model, (a, b), tangent)[1])(0.3, 0.3)
    ref = jax.jit(lambda a, b: jax.jvp(quad, (a, b), tangent)[1])(0.3, 0.3)
    np.testing.assert_allclose(got, ref, rtol=1e-7)


def test_rtol_below_floor_raises():
    with pytest.raises(ValueError, match=r"floor 1e-13"):
        wall_model(RigidBody(0.3, 0.9), rtol=1e-14)
    with pytest.raises(ValueError, match=r"floor 1e-11"):
        wall_model(WuEtAl(0.3, 0.9), kinematics="full", rtol=1e-12)


@pytest.mark.parametrize("rtol", [0.0, -1e-8, float("nan"), "1e-8"])
def test_bad_rtol(rtol):
    with pytest.raises(ValueError, match="rtol"):
        wall_model(RigidBody(0.3, 0.9), rtol=rtol)


def test_bad_kinematics():
    with pytest.raises(ValueError, match="kinematics"):
        wall_model(RigidBody(0.3, 0.9), kinematics="planer")


# --------------------------------------------------------------------------------------------
# Issue 15, defect 12: wall models buildable for every wall, without recompiling


@pytest.mark.parametrize("rtol", [1e-6, 1e-10, 1e-13])
def test_defect_12_every_k_builds_rigid_planar(rtol):
    """k from 0 to 1e4 builds at every rtol down to the floor (k = 100 and 1000 failed at
    1e-10); each model within its certified error plus the exact method's floor of the
    integral definition (mpmath) at points on both scales, r ~ 1 and r ~ k."""
    for k in (0.0, 1e-8, 0.01, 2.0, 30.0, 100.0, 1e3, 1e4):
        m = wall_model(_law("rigid", k), rtol=rtol)
        cert = float(m.max_rel_error)
        assert 0.0 <= cert <= rtol, (k, cert)
        if k in (100.0, 1e4) and rtol == 1e-13:
            r = np.array([0.7, 0.35 * k, 3.0 * k])
            ref = np.array([float(mp_rigid_planar(x, k, dps=20, derivatives=False)[0]) for x in r])
            err = np.max(np.abs(np.asarray(m(r)) / ref - 1.0))
            assert err <= cert + FLOORS["exact"], (k, err, cert)


@pytest.mark.parametrize("law_name,kin", [("wu", "planar"), ("rigid", "full"), ("wu", "full")])
def test_defect_12_large_k_every_law_and_kinematics(law_name, kin):
    for k in (100.0, 1e4):
        m = wall_model(_law(law_name, k), kinematics=kin, rtol=1e-10)
        assert 0.0 < float(m.max_rel_error) <= 1e-10


def test_defect_12_second_wall_compiles_nothing():
    """A new wall (another mu, another k scale: 2 and 1e3) reuses the compiled build and the
    compiled evaluator: no backend compilation at all (counted by JAX's own monitoring
    events). The first build may compile or not (earlier tests in the process)."""
    events = []

    def listen(name, _secs, **_kw):
        if name == "/jax/core/compile/backend_compile_duration":
            events.append(name)

    r = jnp.linspace(0.0, 50.0, 257)
    jax.block_until_ready(wall_model(RigidBody(0.3, 0.9), rtol=1e-8)(r))
    jax.monitoring.register_event_duration_secs_listener(listen)
    try:
        for mu in (0.31, 150.0, 0.0):
            m = wall_model(RigidBody(mu, 0.9), rtol=1e-8)
            jax.block_until_ready(m(r))
    finally:
        jax.monitoring.unregister_event_duration_listener(listen)
    assert events == []


def test_defect_12_k_zero_is_the_exact_zero():
    """mu = 0 (k = 0, a frictionless wall): phi' = 0 exactly, certified 0; d/dmu at mu = 0 is
    the small-k limit phi' ~ k erf(x)/(7 sqrt(pi) x), x = sqrt(3/2) r (from the integral, Eq.
    39-41), times dk/dmu = 3.5 (1 + e)."""
    m = wall_model(RigidBody(0.0, 0.9), rtol=1e-13)
    r = jnp.array([0.0, 1e-300, 0.5, 3.0, 1e5, 1e300, jnp.inf, -2.0])
    assert float(m.max_rel_error) == 0.0
    np.testing.assert_array_equal(m(r), 0.0)
    assert bool(jnp.all(jax.vmap(jax.grad(m))(r) == 0.0))
    rr = np.array([0.0, 0.5, 3.0])
    got = jax.vmap(lambda x: jax.grad(lambda mu: wall_model(RigidBody(mu, 0.9))(x))(0.0))(rr)
    x = math.sqrt(1.5) * rr
    e_over_x = np.where(x > 0, [math.erf(v) / v if v else 0.0 for v in x], 2 / math.sqrt(math.pi))
    want = 3.5 * 1.9 * e_over_x / (7 * math.sqrt(math.pi))
    np.testing.assert_allclose(got, want, rtol=1e-9)


def _rigid_any_mu(mu):
    """A rigid body with any `mu`, past RigidBody's own checks (as a traced law would be)."""
    leaves, tree = jax.tree_util.tree_flatten(RigidBody(0.3, 0.9))
    leaves[0] = jnp.asarray(mu)
    return jax.tree_util.tree_unflatten(tree, leaves)


@pytest.mark.parametrize("mu", [3000.0, float("inf"), -0.1, float("nan")])
def test_defect_12_k_outside_range_refused(mu):
    # (a negative mu is refused by the law itself, naming mu)
    with pytest.raises(ValueError, match=r"k = .* is outside \[0, 10000\]|mu must lie in"):
        wall_model(_rigid_any_mu(mu), rtol=1e-10)


def test_defect_12_k_outside_range_nan_under_jit():
    """Traced: NaN coefficients (never a plausible number) above K_MAX; in range unchanged."""
    f = jax.jit(lambda mu: wall_model(RigidBody(mu, 0.9))(jnp.array([0.0, 1.0, 5.0])))
    assert bool(jnp.all(jnp.isnan(f(3000.0))))
    np.testing.assert_allclose(f(0.3), wall_model(RigidBody(0.3, 0.9))([0.0, 1.0, 5.0]))


def test_defect_12_certificate_catches_the_worst_point():
    """The check grid is fine enough: on a grid 50 times denser (random points in every piece
    and in the tail) the error against the exact method never exceeds the certified one (a
    bound), nor falls far below it. rtol 1e-6 at k = 1e4, where the interpolation error (5e-7)
    dwarfs rounding."""
    k = 1e4
    m = wall_model(_law("rigid", k), rtol=1e-6)
    rng = np.random.default_rng(12)
    s = rng.uniform(0.0, float(m.s_top), 200 * m.terms * m.pieces)
    r = np.concatenate([np.sinh(s), float(m.scale) * 10.0 ** rng.uniform(0.5, 12, 4000)])
    ref = np.asarray(phi_prime_exact(jnp.asarray(r), k))
    err = np.max(np.abs(np.asarray(m(r)) / ref - 1.0))
    cert = float(m.max_rel_error)
    assert 0.5 * cert < err <= cert, (err, cert)


@pytest.mark.parametrize("dtype", [jnp.float32, jnp.float64])
def test_edges_of_r(dtype):
    """r = 0, subnormal, tiny, 1e300 (float64), the largest float, inf, NaN, negative: even,
    finite value and d/dr, within bounds [0, 1/7], NaN in gives NaN, under jit, vmap, grad."""
    m = wall_model(_law("rigid", 30.0), rtol=1e-6 if dtype == jnp.float32 else 1e-10)
    fi = jnp.finfo(dtype)
    big = [1e300] if dtype == jnp.float64 else [1e30]
    r = jnp.array(
        [
            0.0,
            float(fi.smallest_subnormal),
            float(fi.tiny),
            1e-20,
            0.3,
            7.0,
            2e3,
            *big,
            float(fi.max),
            jnp.inf,
        ],
        dtype,
    )
    for f in (m, jax.jit(m), jax.vmap(m)):
        v = f(r)
        assert v.dtype == dtype
        np.testing.assert_array_equal(v, f(-r))
        assert bool(jnp.all((v >= 0) & (v <= 1 / 7)))
    g = jax.jit(jax.vmap(jax.grad(m)))(r)
    assert bool(jnp.all(jnp.isfinite(g))) and bool(jnp.all(g <= 0))
    np.testing.assert_array_equal(g, -jax.vmap(jax.grad(m))(-r))
    assert bool(jnp.isnan(m(jnp.asarray(jnp.nan, dtype))))
    assert bool(jnp.isnan(jax.grad(m)(jnp.asarray(jnp.nan, dtype))))
    # the tail is c_1 k / r to rounding far out
    far = jnp.asarray(big[0], dtype)
    np.testing.assert_allclose(float(m(far)) * float(far), C1 * 30.0, rtol=1e-5)


class _UserRigid:
    """A user law (not a CollisionLaw) equal to the rigid body: g = min(psi / 7, 1)."""

    def __init__(self, mu, e_w=1.0):
        self.mu, self.e_w = mu, e_w

    psi_breaks = (7.0,)
    psi_sat = 7.0

    def g(self, psi):
        return jnp.minimum(psi / 7.0, 1.0)


jax.tree_util.register_pytree_node(
    _UserRigid, lambda s: ((s.mu, s.e_w), None), lambda _, ch: _UserRigid(*ch)
)


@pytest.mark.parametrize("k", [0.5, 1e3])
def test_defect_12_user_law_against_exact(k):
    """A user law equal to the rigid body builds at both scales of k, and matches the exact
    closed form (independent of the quadrature it is built from) within its certificate plus
    the user-law floor."""
    m = wall_model(_UserRigid(k / 7.0), rtol=1e-10)
    cert = float(m.max_rel_error)
    assert 0.0 < cert <= 1e-10
    r = jnp.concatenate([jnp.zeros(1), jnp.geomspace(1e-3, 1e3 * max(k, 1.0), 300)])
    err = float(jnp.max(jnp.abs(m(r) / phi_prime_exact(r, k) - 1.0)))
    assert err <= cert + FLOORS["user"], (err, cert)
