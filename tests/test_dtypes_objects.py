"""Half-precision inputs, and laws, methods and wall models as values (issue 23, items 6 and 7).

dtypes: float16 and bfloat16 are computed in float32 and cast back (`jaxbc._src.domain.
in_float32`). The reference of each public function is its float64 evaluation at the same
inputs (every input below is exact in both half dtypes); the float64 paths are checked against
mpmath and paper limits by the other test files. A half-precision result is then the float64
value rounded once (half an ulp) plus float32's own error (below 1e-5, tests/test_float32.py):
within one `eps` of the dtype, relative.

Objects: the reference for a jitted call is `phi'(0, k) = 2 atan(k)/(7 pi)` (docs/model.md);
recompilation is counted by traces of the Python function, never by time.
"""

import functools
import math
import pickle

import jax
import jax.numpy as jnp
import numpy as np
import pytest

import jaxbc
from jaxbc import boundary as B
from jaxbc.methods import Exact, Fit, Quadrature, Series, Surrogate

HALF = {"float16": jnp.float16, "bfloat16": jnp.bfloat16}
R = [0.0, 0.5, 1.5, 4.0]  # exact in float16 and bfloat16
K = 3.0625  # 3.5 mu (1 + e_w) with mu = 0.5, e_w = 0.75: exact too
MU, E_W = 0.5, 0.75
U, THETA, ALPHA, ALPHA_MAX, RHO = [0.0, 0.5, -1.25], 0.25, 0.25, 0.625, 2048.0
STRESS = dict(rho_p=RHO, alpha_max=ALPHA_MAX, mu=MU, e_w=E_W)


def _model():
    return _MODEL.setdefault(0, jaxbc.wall_model(jaxbc.RigidBody(MU, E_W), rtol=1e-8))


_MODEL = {}


def _by_method(method, r, k):
    return jaxbc.effective_specularity(r, k, method=method)


#: name -> (function of the array inputs, the inputs): every public function of jaxbc.__all__
#: that takes arrays, each method of effective_specularity, the law's methods, a wall model
CASES = {
    "effective_specularity exact": (lambda r, k: jaxbc.effective_specularity(r, k), (R, K)),
    **{
        f"effective_specularity {m}": (functools.partial(_by_method, m), (R, K))
        for m in ("quadrature", "surrogate", "fit")
    },
    "effective_specularity series": (
        lambda r, k: jaxbc.effective_specularity(r, k, method=Series()),
        (R, 0.75),
    ),
    "effective_specularity wu": (
        lambda r, k: jaxbc.effective_specularity(r, k, law="wu", method="quadrature"),
        (R, K),
    ),
    "effective_specularity full": (
        lambda r, k: jaxbc.effective_specularity(r, k, kinematics="full", method="quadrature"),
        (R, K),
    ),
    "effective_specularity law": (
        lambda r, mu, e: jaxbc.effective_specularity(r, law=jaxbc.WuEtAl(mu, e, 0.25)),
        (R, MU, E_W),
    ),
    "phi_prime_quadrature": (lambda r, k: jaxbc.phi_prime_quadrature(r, k), (R, K)),
    "phi0_eq44": (lambda k: jaxbc.phi0_eq44(k), ([0.125, 1.0, K, 8.0],)),
    "specularity": (
        lambda u, t, mu, e: jaxbc.specularity(u, t, mu=mu, e_w=e),
        (U, THETA, MU, E_W),
    ),
    "specularity spin": (
        lambda u, t, mu, e, d, g: jaxbc.specularity(u, t, mu=mu, e_w=e, d_p=d, dudn=g),
        (U[1:], THETA, MU, E_W, 0.125, 2.0),  # phi = inf at u_sl = 0 with spin
    ),
    "normalised_slip": (lambda u, t: jaxbc.normalised_slip(u, t), (U, THETA)),
    "specularity_times_slip": (
        lambda u, t, mu, e: jaxbc.specularity_times_slip(u, t, mu=mu, e_w=e),
        (U, THETA, MU, E_W),
    ),
    "bagnold_g0": (lambda a, m: B.bagnold_g0(a, m), ([0.125, ALPHA, 0.5], ALPHA_MAX)),
    "collisional_wall_stress": (
        lambda u, t, a: B.collisional_wall_stress(u, t, a, **STRESS),
        (U, THETA, ALPHA),
    ),
    "slip_residual": (
        lambda tr, u, t, a: B.slip_residual(u, t, a, traction=tr, **STRESS),
        (1.5, U, THETA, ALPHA),
    ),
    "wall_dissipation": (
        lambda u, t, a, e: B.wall_dissipation(u, t, a, rho_p=RHO, alpha_max=ALPHA_MAX, e_w=e),
        (0.5, [0.125, THETA], ALPHA, E_W),
    ),
    "granular_energy_flux": (
        lambda u, t, a: B.granular_energy_flux(u, t, a, **STRESS),
        (U, THETA, ALPHA),
    ),
    "energy_flux_residual": (
        lambda q, u, t, a: B.energy_flux_residual(u, t, a, conductive_flux_into_flow=q, **STRESS),
        (2.0, U, THETA, ALPHA),
    ),
    "jenkins_sliding_ratio": (lambda mu: B.jenkins_sliding_ratio(mu), ([0.125, MU],)),
    "jenkins_no_sliding_ratio": (
        lambda r, e: B.jenkins_no_sliding_ratio(r, e, 0.25),
        (R[1:], E_W),
    ),
    "stress_ratio": (lambda r, p, e: B.stress_ratio(r, p, e), (R[1:], 0.125, E_W)),
    "normalised_stress_ratio": (
        lambda r, p, e: B.normalised_stress_ratio(r, p, e, 0.25),
        (R[1:], 0.125, E_W),
    ),
    "k_parameter": (lambda mu, e: jaxbc.k_parameter(mu, e), ([0.125, MU], E_W)),
    "law psi": (
        lambda mu, e, cn, ct: jaxbc.RigidBody(mu, e).psi(cn, ct, 0.25),
        (MU, E_W, 1.0, [0.5, 2.0]),
    ),
    "law impulse_ratio": (
        lambda mu, e, cn, ct: jaxbc.WuEtAl(mu, e).impulse_ratio(cn, ct),
        (MU, E_W, 1.0, [0.5, 2.0]),
    ),
    "law rebound": (
        lambda mu, e, cn, ct: jaxbc.RigidBody(mu, e).rebound(cn, ct, 0.25),
        (MU, E_W, 1.0, [0.5, 4.0]),
    ),
    "law tangential_restitution": (
        lambda mu, e, cn, ct: jaxbc.RigidBody(mu, e).tangential_restitution(cn, ct),
        (MU, E_W, 1.0, [0.0, 0.5, 4.0]),
    ),
    "law rebound_patch_velocity": (
        lambda mu, e, p: jaxbc.WuEtAl(mu, e).rebound_patch_velocity(p),
        (MU, E_W, [-2.0, 0.5, 3.0]),
    ),
    "law g": (lambda mu, e, p: jaxbc.WuEtAl(mu, e).g(p), (MU, E_W, [0.5, 3.0, 6.0])),
    "wall model": (lambda r: _model()(r), (R,)),
    "wall model value_and_derivative": (lambda r: _model().value_and_derivative(r), (R,)),
}


def _leaves(out):
    return [np.asarray(x, np.float64) for x in jax.tree_util.tree_leaves(out)]


def _close(got, ref, dtype, what):
    eps = float(jnp.finfo(dtype).eps)
    for g, r in zip(_leaves(got), _leaves(ref), strict=True):
        assert np.all(np.isfinite(g)), (what, g)
        scale = np.max(np.abs(r), initial=0.0)
        err = np.abs(g - r)
        assert np.all(err <= eps * np.abs(r) + 1e-3 * eps * scale), (what, g, r)


def _call(name, dtype):
    f, args = CASES[name]
    return f(*(jnp.asarray(a, dtype) for a in args))


@pytest.mark.parametrize("name", list(CASES))
@pytest.mark.parametrize("half", list(HALF))
def test_dtypes_half_precision_follows_float64(half, name):
    dtype = HALF[half]
    got = _call(name, dtype)
    for x in jax.tree_util.tree_leaves(got):
        assert x.dtype == dtype, (name, x.dtype)
    _close(got, _call(name, jnp.float64), dtype, name)


# both half dtypes of a method on one xdist worker: they share its float64 reference and its
# float32 programs (float16 and bfloat16 are computed in float32), compiled once
@pytest.mark.parametrize(
    "method",
    [
        pytest.param(m, marks=pytest.mark.xdist_group(f"half-gradients-{m}"))
        for m in ["exact", "quadrature", "surrogate", "fit"]
    ],
)
@pytest.mark.parametrize("half", list(HALF))
def test_dtypes_half_precision_gradients(half, method):
    # first and second derivatives in r, in the input's dtype (eagerly, as a user calls them:
    # under jit XLA may drop the cast to the half dtype between two float32 steps), close to
    # float64's
    dtype = HALF[half]
    got = _grads_in_r(method, jnp.asarray(R[1:], dtype))
    assert all(g.dtype == dtype for g in got)
    _close(got, _float64_grads(method), dtype, method)


def _grads_in_r(method, x):
    """d phi'/dr and d2 phi'/dr2 at the points `x`, in their dtype."""
    f = lambda r: jaxbc.effective_specularity(r, jnp.asarray(K, x.dtype), method=method)  # noqa: E731
    return jax.vmap(jax.grad(f))(x), jax.vmap(jax.grad(jax.grad(f)))(x)


@functools.cache
def _float64_grads(method):
    """The float64 reference, once per method (both half dtypes compare with it), compiled."""
    grads = jax.jit(functools.partial(_grads_in_r, method))
    return tuple(np.asarray(g) for g in grads(jnp.asarray(R[1:], jnp.float64)))


def test_dtypes_float16_quadrature_finite_at_r0():
    # issue 23: float16 quadrature gave NaN at r = 0 ([nan, 0.038]); phi'(0, k) = 2 atan(k)/(7 pi)
    k = jnp.asarray(K, jnp.float16)
    got = jaxbc.effective_specularity(jnp.asarray([0.0, 1.0], jnp.float16), k, method="quadrature")
    assert got.dtype == jnp.float16 and np.all(np.isfinite(np.asarray(got, np.float64)))
    ref = 2 * math.atan(K) / (7 * math.pi)
    assert abs(float(got[0]) - ref) <= float(jnp.finfo(jnp.float16).eps) * ref


@pytest.mark.parametrize("half", list(HALF))
def test_dtypes_half_precision_jit_and_domain(half):
    # jitted in the dtype; a concrete bad value still raises naming the parameter (bfloat16
    # was refused as "not a real number"), and NaN under jit
    dtype = HALF[half]
    r = jnp.asarray(R, dtype)
    got = jax.jit(lambda x: jaxbc.effective_specularity(x, jnp.asarray(K, dtype)))(r)
    assert got.dtype == dtype
    _close(got, jaxbc.effective_specularity(jnp.asarray(R), K), dtype, "jit")
    with pytest.raises(ValueError, match=r"theta must lie in \[0, inf\]"):
        jaxbc.normalised_slip(r, jnp.asarray(-1.0, dtype))
    with pytest.raises(ValueError, match=r"mu must lie in \[0, inf\]"):
        jaxbc.RigidBody(jnp.asarray(-0.5, dtype), 0.5)
    bad = jax.jit(lambda t: jaxbc.normalised_slip(r, t))(jnp.asarray(-1.0, dtype))
    assert bad.dtype == dtype and np.all(np.isnan(np.asarray(bad, np.float64)))


def test_dtypes_bfloat16_law_keeps_its_dtype():
    law = jaxbc.RigidBody(jnp.asarray(MU, jnp.bfloat16), jnp.asarray(E_W, jnp.bfloat16))
    assert law.mu.dtype == jnp.bfloat16 and law.k.dtype == jnp.bfloat16
    assert float(law.k) == K  # exact in bfloat16


# ---- laws, methods and wall models as values


def _traces(f):
    count = [0]

    def g(*a):
        count[0] += 1
        return f(*a)

    return g, count


def test_hashable_laws_jit_static_argument():
    f, count = _traces(lambda x, law: jaxbc.effective_specularity(x, law=law))
    jf = jax.jit(f, static_argnums=1)
    ref = 2 * math.atan(K) / (7 * math.pi)  # phi'(0, k), docs/model.md
    assert float(jf(0.0, jaxbc.RigidBody(MU, E_W))) == pytest.approx(ref, rel=1e-14)
    assert float(jf(0.0, jaxbc.RigidBody(MU, E_W))) == pytest.approx(ref, rel=1e-14)
    assert count[0] == 1  # an equal law: no new trace
    jf(0.0, jaxbc.RigidBody(0.25, E_W))
    assert count[0] == 2  # another value: a new program


@pytest.mark.parametrize(
    ("a", "b", "equal"),
    [
        (lambda: jaxbc.RigidBody(MU, E_W), lambda: jaxbc.RigidBody(MU, E_W), True),
        (lambda: jaxbc.RigidBody(MU, E_W), lambda: jaxbc.RigidBody(MU, 0.5), False),
        (lambda: jaxbc.RigidBody(MU, E_W), lambda: jaxbc.WuEtAl(MU, E_W), False),
        (lambda: jaxbc.WuEtAl(MU, E_W), lambda: jaxbc.WuEtAl(MU, E_W, 0.25), False),
        (lambda: jaxbc.RigidBody(MU, E_W), lambda: jaxbc.RigidBody(np.float32(MU), E_W), False),
        (lambda: jaxbc.RigidBody([MU, 1.0], E_W), lambda: jaxbc.RigidBody([MU, 1.0], E_W), True),
        (lambda: Fit(phi0=0.125), lambda: Fit(phi0=0.125), True),
        (lambda: Fit(phi0=0.125), lambda: Fit(), False),
        (lambda: Fit(), lambda: Fit(), True),
        (lambda: Quadrature(nodes=32), lambda: Quadrature(nodes=32), True),
        (lambda: Quadrature(nodes=32), lambda: Quadrature(), False),
        (lambda: Exact(), lambda: Exact(), True),
        (lambda: Exact(), lambda: Surrogate(), False),
    ],
)
def test_hashable_laws_hash_consistent_with_eq(a, b, equal):
    x, y = a(), b()
    assert (x == y) is equal and (x != y) is not equal
    if equal:
        assert hash(x) == hash(y)
    assert x == x and len({x, y}) == (1 if equal else 2)
    assert x != "rigid"


def test_hashable_laws_method_jit_static_argument():
    f, count = _traces(lambda x, m: jaxbc.effective_specularity(x, K, method=m))
    jf = jax.jit(f, static_argnums=1)
    ref = 2 * math.atan(K) / (7 * math.pi)
    for _ in range(2):
        assert float(jf(0.0, Quadrature(nodes=32))) == pytest.approx(ref, rel=1e-10)
    assert count[0] == 1


def test_hashable_laws_traced_leaves_raise_type_error():
    def f(mu):
        law = jaxbc.RigidBody(mu, E_W)
        with pytest.raises(TypeError, match="traced leaves"):
            hash(law)
        with pytest.raises(TypeError, match="traced leaves"):
            _ = law == jaxbc.RigidBody(MU, E_W)
        return mu

    jax.jit(f)(MU)


def test_pickled_wall_model_equal_to_its_original():
    model = _model()
    back = pickle.loads(pickle.dumps(model))
    assert back == model and hash(back) == hash(model)
    assert back.law == model.law and pickle.loads(pickle.dumps(model.law)) == model.law
    # the same wall built again is the same value; another rtol, law or kinematics is not
    assert jaxbc.wall_model(jaxbc.RigidBody(MU, E_W), rtol=1e-8) == model
    assert jaxbc.wall_model(jaxbc.RigidBody(MU, E_W), rtol=1e-6) != model
    assert jaxbc.wall_model(jaxbc.RigidBody(MU, 0.5), rtol=1e-8) != model
    full = jaxbc.wall_model(jaxbc.RigidBody(MU, E_W), kinematics="full", rtol=1e-8)
    assert full != model and pickle.loads(pickle.dumps(full)) == full
    # and it evaluates as the original: phi'(0, k) = 2 atan(k)/(7 pi)
    assert float(back(0.0)) == pytest.approx(2 * math.atan(K) / (7 * math.pi), rel=1e-8)


def test_pickled_wall_model_as_jit_static_argument():
    f, count = _traces(lambda x, m: m(x))
    jf = jax.jit(f, static_argnums=1)
    model = _model()
    a = jf(jnp.asarray(R), model)
    b = jf(jnp.asarray(R), pickle.loads(pickle.dumps(model)))
    assert count[0] == 1 and np.array_equal(np.asarray(a), np.asarray(b))


@pytest.mark.parametrize("half", list(HALF))
def test_dtypes_half_precision_montecarlo(half):
    # Monte Carlo against the exact phi'(0, k) = 2 atan(k)/(7 pi), within its error bar
    dtype = HALF[half]
    key = jax.random.PRNGKey(0)
    mean, err = jaxbc.MonteCarlo(key, n_samples=200_000).estimate(
        jnp.asarray(0.0, dtype), jnp.asarray(K, dtype)
    )
    assert mean.dtype == dtype and err.dtype == dtype
    ref = 2 * math.atan(K) / (7 * math.pi)
    assert 0 < float(err) < 1e-3
    assert abs(float(mean) - ref) <= 5 * float(err) + float(jnp.finfo(dtype).eps) * ref


def test_method_is_an_abstract_base():
    # issue 27: a Method without `evaluate` was instantiable and failed only when called
    from jaxbc.methods import Method

    with pytest.raises(TypeError, match="abstract"):
        Method()

    class NoEvaluate(Method):
        name = "none"

    with pytest.raises(TypeError, match="evaluate"):
        NoEvaluate()
