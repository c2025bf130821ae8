"""The contract every phi' method keeps, for every law and kinematics it supports.

``jit``, ``vmap``, ``grad`` (in ``r``, ``k`` and the law's parameters), float32 and float64,
even in ``r``, ``r = +-inf`` gives 0, ``k = 0`` gives 0, NaN propagates, values in the physical
range, and the stated range of ``k`` enforced (``ValueError`` eagerly, NaN under ``jit``).
The references are limits derived on paper (docs/model.md), not the implementation.
"""

import math

import jax
import jax.numpy as jnp
import numpy as np
import pytest

import jaxbc
from jaxbc.methods import Exact, Fit, Quadrature, Series, Surrogate

LAWS = {"rigid": jaxbc.RigidBody, "wu": jaxbc.WuEtAl}
CASES = [
    (method, law, kin)
    for method in (Exact(), Series(), Fit(), Fit(phi0=0.08), Quadrature(), Surrogate())
    for law in ("rigid", "wu")
    for kin in ("planar", "full")
    if method.supports(law, kin)
]
IDS = [
    f"{m.name}{'(phi0)' if getattr(m, 'phi0', None) is not None else ''}-{a}-{b}"
    for m, a, b in CASES
]
#: Upper bound of phi' over r for the law: 1/7 (rigid, no sliding) or Wu's peak 0.1489.
BOUND = {"rigid": 1.0 / 7.0, "wu": 0.149}


def _k_max(method, law):
    return min(method.k_range(law)[1], 0.9 if method.name == "series" else 50.0)


@pytest.mark.parametrize("method,law,kin", CASES, ids=IDS)
@pytest.mark.parametrize("dtype", [jnp.float32, jnp.float64])
def test_contract(method, law, kin, dtype):
    kmax = _k_max(method, law)
    r = jnp.asarray([0.0, 0.3, -0.3, 2.0, -2.0, 40.0, jnp.inf, -jnp.inf, jnp.nan], dtype)
    k = jnp.asarray(kmax / 2, dtype)
    f = jax.jit(lambda a, b: method(a, b, law=law, kinematics=kin))
    v = np.asarray(f(r, k))
    assert v.dtype == dtype
    assert np.all(np.isfinite(v[:-1])) and np.isnan(v[-1])  # NaN propagates
    assert v[1] == v[2] and v[3] == v[4]  # even in r
    assert v[6] == 0.0 and v[7] == 0.0  # r = +-inf: all sliding, phi' -> 0
    assert np.all((v[:-1] >= 0) & (v[:-1] <= BOUND[law]))
    if method.name != "fit" or method.phi0 is None:
        # r = 0 is the no-slip limit of the law: 2 atan(k)/(7 pi) for the rigid planar case
        if law == "rigid" and kin == "planar":
            tol = {"exact": 1e-6, "quadrature": 1e-5, "surrogate": 3.3e-3}.get(method.name, 0.1)
            assert v[0] == pytest.approx(2 * math.atan(float(k)) / (7 * math.pi), rel=tol)
    # k = 0: no friction, no tangential momentum
    assert float(f(jnp.asarray(0.7, dtype), jnp.asarray(0.0, dtype))) == 0.0
    # vmap agrees with the broadcast call
    vm = jax.vmap(lambda a: method(a, k, law=law, kinematics=kin))(r[:6])
    np.testing.assert_allclose(np.asarray(vm), v[:6], rtol=4 * jnp.finfo(dtype).eps)
    # gradients in r and k finite, including r = 0, large r and r = inf; d/dr = 0 at r = 0
    g = jax.jit(jax.vmap(jax.grad(lambda a, b: method(a, b, law=law, kinematics=kin), (0, 1))))
    gr, gk = (np.asarray(x) for x in g(r[:8], jnp.full(8, k)))
    assert np.all(np.isfinite(gr)) and np.all(np.isfinite(gk))
    if method.name != "fit":  # Eq. 43 is linear in |r| at r = 0 (a kink)
        assert gr[0] == 0.0


@pytest.mark.parametrize("method,law,kin", CASES, ids=IDS)
def test_grad_in_law_parameters(method, law, kin):
    """A law instance carries k: d phi'/d mu = (dk/d mu) d phi'/dk = 3.5 (1 + e_w) d phi'/dk."""
    mu, e_w = 0.05, 0.9
    kk = 3.5 * mu * (1 + e_w)
    assert kk < method.k_range(law)[1]
    dmu = jax.grad(lambda m: method(0.4, law=LAWS[law](m, e_w), kinematics=kin))(mu)
    dk = jax.grad(lambda b: method(0.4, b, law=law, kinematics=kin))(kk)
    assert float(dmu) == pytest.approx(3.5 * (1 + e_w) * float(dk), rel=1e-9)


@pytest.mark.parametrize("method,law,kin", CASES, ids=IDS)
def test_stated_range_enforced(method, law, kin):
    lo, hi = method.k_range(law)
    with pytest.raises(ValueError, match=r"k must lie in \[0, "):
        method(0.5, -1.0, law=law, kinematics=kin)
    fj = jax.jit(lambda b: method(0.5, b, law=law, kinematics=kin))  # one program for both
    assert np.isnan(float(fj(-1.0)))
    if math.isfinite(hi):
        with pytest.raises(ValueError, match=f"stated range of method '{method.name}'.*use"):
            method(0.5, 2 * hi, law=law, kinematics=kin)
        assert np.isnan(float(fj(2 * hi)))


@pytest.mark.parametrize("method", [Exact(), Series(), Fit(), Surrogate()], ids=lambda m: m.name)
def test_unsupported_combination_lists_what_is_available(method):
    with pytest.raises(ValueError, match=r"does not support law='wu' with kinematics='full'"):
        method(0.5, 0.5, law="wu", kinematics="full")


def test_methods_are_pytrees_and_options_are_static_or_leaves():
    leaves, tree = jax.tree_util.tree_flatten(Fit(phi0=0.05))
    assert len(leaves) == 1
    assert jax.tree_util.tree_leaves(Quadrature(nodes=32)) == []
    assert hash(Quadrature(nodes=32)) == hash(Quadrature(nodes=32))
    # phi0 is differentiable: Eq. 43's first branch at r = 0 is phi0 itself
    assert float(jax.grad(lambda p: Fit(phi0=p)(0.0, 2.0))(0.05)) == 1.0
