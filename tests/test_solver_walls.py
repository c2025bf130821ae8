"""The solvers' wall path (`phi_prime_in_range`, `wall_terms`): value and derivatives in one pass.

The solvers evaluate `phi'` through one `custom_jvp` per method (the value with `d phi'/dr`, and
`d phi'/dk` only where `k` moves). References: mpmath (tests/reference/rigid_planar.py) for the
exact method's partials; central differences of each method's own checked values
(`effective_specularity`, a separate code path) for every method; per-wall evaluation for the
stacked walls.
"""

from __future__ import annotations

import math

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from jax.extend import core as jcore

import jaxbc
from jaxbc._src.collision import resolve_law
from jaxbc._src.methods.evaluation import phi_prime_in_range
from jaxbc._src.solvers import walls as walls_impl
from jaxbc._src.solvers.closures import Material
from jaxbc.methods import Exact, Fit, Quadrature, Series, Surrogate
from tests.reference.rigid_planar import phi_prime as mp_rigid_planar

R = np.array([0.0, 1e-3, -0.2, 0.7, 1.9, -4.0, 30.0])
K = 1.4


def _models():
    rigid = jaxbc.wall_model(jaxbc.RigidBody(K / (3.5 * 2.0), 1.0), rtol=1e-10)
    wu = jaxbc.wall_model(jaxbc.WuEtAl(K / (3.5 * 2.0), 1.0), rtol=1e-10)
    return rigid, wu


CASES = [
    (Exact(), "rigid", "planar"),
    (Fit(), "rigid", "planar"),
    (Fit(phi0=0.1), "rigid", "planar"),
    (Series(), "rigid", "planar"),
    (Surrogate(), "wu", "planar"),
    (Quadrature(), "rigid", "planar"),
    (Quadrature(), "wu", "planar"),
    (Quadrature(), "wu", "full"),
]


def _in_range(method, r, k, law, kinematics):
    return phi_prime_in_range(method, r, k, resolve_law(law), kinematics)


def _partials(method, law, kinematics, r, k):
    f = lambda r_, k_: _in_range(method, r_, k_, law, kinematics)  # noqa: E731
    _, dr = jax.jvp(f, (r, k), (jnp.ones_like(r), jnp.zeros_like(k)))
    _, dk = jax.jvp(f, (r, k), (jnp.zeros_like(r), jnp.ones_like(k)))
    return f(r, k), dr, dk


def test_exact_partials_against_mpmath():
    r = jnp.asarray(R)
    k = jnp.full_like(r, K)
    phi, dr, dk = _partials(Exact(), "rigid", "planar", r, k)
    for i, ri in enumerate(R):
        v, vr, vk = (float(x) for x in mp_rigid_planar(abs(ri), K))
        vr = vr * math.copysign(1.0, ri) if ri else 0.0  # phi' is even in r
        assert float(phi[i]) == pytest.approx(v, rel=1e-13)
        assert float(dr[i]) == pytest.approx(vr, rel=1e-11, abs=1e-15)
        assert float(dk[i]) == pytest.approx(vk, rel=1e-11)


@pytest.mark.parametrize("method,law,kin", CASES, ids=lambda c: getattr(c, "name", str(c)))
def test_partials_against_central_differences(method, law, kin):
    # central differences of the method's checked values (effective_specularity), step h,
    # with Richardson extrapolation: error O(h^4)
    lo, hi = method.k_range(law)
    k0 = min(K, 0.5 * hi)
    r = jnp.asarray(R[1:])  # phi' is even and has a corner at r = 0 for the fit
    k = jnp.full_like(r, k0)
    phi, dr, dk = _partials(method, law, kin, r, k)

    def ref(rr, kk):
        return np.asarray(
            jaxbc.effective_specularity(rr, kk, law=law, kinematics=kin, method=method)
        )

    np.testing.assert_allclose(np.asarray(phi), ref(r, k), rtol=1e-14, atol=1e-300)

    def diff(f, h):
        d1 = (f(h) - f(-h)) / (2 * h)
        d2 = (f(h / 2) - f(-h / 2)) / h
        return (4 * d2 - d1) / 3

    h = 1e-3 * np.maximum(np.abs(np.asarray(r)), 1e-2)
    fd_r = diff(lambda e: ref(r + e, k), h)
    fd_k = diff(lambda e: ref(r, k + e), 1e-3 * k0)
    scale_r = np.abs(np.asarray(phi)) / np.maximum(np.abs(np.asarray(r)), 1e-2)
    np.testing.assert_allclose(np.asarray(dr), fd_r, rtol=1e-7, atol=1e-7 * scale_r.max())
    np.testing.assert_allclose(np.asarray(dk), fd_k, rtol=1e-7, atol=1e-9)


@pytest.mark.parametrize("law", ["rigid", "wu"])
def test_wall_model_partials_against_its_own_derivative(law):
    rigid, wu = _models()
    model = rigid if law == "rigid" else wu
    r = jnp.asarray(np.concatenate([R, [1e6, -1e12, np.inf]]))
    k = jnp.full_like(r, K)
    phi, dr, dk = _partials(model, law, "planar", r, k)
    v, d = model.value_and_derivative(r)
    np.testing.assert_allclose(np.asarray(phi), np.asarray(v), rtol=1e-14, atol=0)
    np.testing.assert_allclose(np.asarray(dr), np.asarray(d), rtol=1e-12, atol=1e-16)
    assert np.all(np.asarray(dk) == 0)  # a model is built for one k
    # and against the accurate method it was built from (its certified error, 1e-10)
    ref_v, ref_d, _ = _partials(Exact() if law == "rigid" else Quadrature(), law, "planar", r, k)
    np.testing.assert_allclose(np.asarray(phi), np.asarray(ref_v), rtol=1e-10, atol=0)
    np.testing.assert_allclose(np.asarray(dr), np.asarray(ref_d), rtol=1e-7, atol=1e-10)
    # another wall's k: NaN, as the checked path gives under jit
    assert np.isnan(float(_in_range(model, jnp.asarray(0.3), jnp.asarray(2.0 * K), law, "planar")))


def test_limits_and_out_of_range():
    # r = +-inf gives 0 with zero slope, k = inf the no-sliding limit, k out of range NaN
    r = jnp.asarray([np.inf, -np.inf, 0.5, 0.5, np.nan])
    k = jnp.asarray([1.0, 1.0, np.inf, 20.0, 1.0])
    for method in (Exact(), Quadrature()):
        phi, dr, dk = _partials(method, "rigid", "planar", r, k)
        np.testing.assert_array_equal(np.asarray(phi)[:3], [0.0, 0.0, 1.0 / 7.0])
        np.testing.assert_array_equal(np.asarray(dr)[:3], 0.0)
        assert np.isnan(np.asarray(phi)[4])
    phi = _in_range(Fit(), r, k, "rigid", "planar")
    assert np.isnan(np.asarray(phi)[3])  # Eq. 44 is refused beyond k = 10


def test_derivative_in_method_parameters():
    # Fit.phi0 carries a tangent: the rule differentiates the evaluation itself (Eq. 43 is
    # linear-quadratic in phi0 on its first branch)
    r, k = jnp.asarray(0.05), jnp.asarray(2.0)

    def f(p):
        return _in_range(Fit(phi0=p), r, k, "rigid", "planar")

    p = 0.08
    fd = (f(p + 1e-6) - f(p - 1e-6)) / 2e-6
    assert float(jax.grad(f)(jnp.asarray(p))) == pytest.approx(float(fd), rel=1e-7)


def _terms(walls, dtype=jnp.float64):
    mat = walls_impl.cast_leaves(Material(), dtype)
    u = jnp.asarray([0.1, -0.2])
    th = jnp.asarray([0.3, 0.4])
    al = jnp.asarray([0.3, 0.35])
    du = jnp.asarray([0.5, 0.7])
    return lambda *p: walls_impl.wall_terms(walls, *p, mat), (u, th, al, du)


def test_stacked_wall_models_agree_with_each_wall():
    # a wall model on both walls, its coefficients cast separately (as the solvers do): one
    # evaluation under vmap, equal to each wall's own evaluation
    rigid, _ = _models()
    mu = K / 7.0
    b = walls_impl.cast_leaves(couette_wall(mu, rigid), jnp.float64)
    t = walls_impl.cast_leaves(couette_wall(mu, rigid), jnp.float64)
    assert walls_impl.stack_walls([b, t]) is None  # not the same leaves
    f, args = _terms((b, t))
    s, d = f(*args)
    for i, w in enumerate((b, t)):
        fi, _ = _terms((w,))
        si, di = fi(*(a[i : i + 1] for a in args))
        np.testing.assert_allclose(np.asarray(s[i]), np.asarray(si[0]), rtol=1e-15)
        np.testing.assert_allclose(np.asarray(d[i]), np.asarray(di[0]), rtol=1e-15)
    # and the derivative: the JVP of the stacked terms is that of each wall's
    _, ts = jax.jvp(f, args, args)
    for i, w in enumerate((b, t)):
        fi, _ = _terms((w,))
        _, ti = jax.jvp(fi, tuple(a[i : i + 1] for a in args), tuple(a[i : i + 1] for a in args))
        np.testing.assert_allclose(np.asarray(ts[0][i]), np.asarray(ti[0][0]), rtol=1e-14)


def couette_wall(mu, method, **kw):
    return jaxbc.couette.Wall(mu=mu, e_w=1.0, method=method, **kw)


def _equations(jaxpr):
    n = 0
    for eqn in jaxpr.eqns:
        n += 1
        for p in eqn.params.values():
            for sub in p if isinstance(p, list | tuple) else [p]:
                if isinstance(sub, jcore.ClosedJaxpr):
                    n += _equations(sub.jaxpr)
                elif isinstance(sub, jcore.Jaxpr):
                    n += _equations(sub)
    return n


def test_separately_cast_walls_are_one_traced_copy():
    # program size (load-independent): two separately cast copies of one wall model trace
    # phi' once, as one shared wall object does
    rigid, _ = _models()
    w = walls_impl.cast_leaves(couette_wall(K / 7.0, rigid), jnp.float64)
    w2 = walls_impl.cast_leaves(couette_wall(K / 7.0, rigid), jnp.float64)

    def size(walls):
        f, args = _terms(walls)
        return _equations(jax.make_jaxpr(lambda *p: jax.jvp(f, p, p))(*args).jaxpr)

    assert size((w, w2)) <= 1.1 * size((w, w))


def test_wall_model_solver_path_float32():
    # float32: the cos(j theta) sums stay within the float32 floor of a wall model (2e-6) of
    # the float64 evaluation, as the Clenshaw evaluator does
    from jaxbc._src.methods.wall_model import _solver_value_and_slope

    for mu in (0.3, 300.0):
        model = jaxbc.wall_model(jaxbc.RigidBody(np.float32(mu), np.float32(0.9)), rtol=1e-5)
        r = np.concatenate([-np.logspace(-6, 12, 601), [0.0], np.linspace(-40, 40, 801)])
        f32 = [jnp.asarray(a).astype(jnp.float32) for a in (model.coef, model.scale, model.s_top)]
        v, d = _solver_value_and_slope(*f32, jnp.asarray(r, jnp.float32), model.pieces)
        v64, d64 = model.value_and_derivative(jnp.asarray(r, jnp.float64))
        v64, d64 = np.asarray(v64), np.asarray(d64)
        np.testing.assert_allclose(np.asarray(v, float), v64, rtol=2e-6, atol=0)
        np.testing.assert_allclose(np.asarray(d, float), d64, rtol=0, atol=2e-6 * np.abs(d64).max())
