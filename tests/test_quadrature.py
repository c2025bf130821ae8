"""Quadrature for any law and both kinematics, against independent references.

References: the closed form (rigid, planar; ``jaxbc.exact``), an mpmath evaluation of the integral
definition in the other order (``scripts/make_law_reference.py`` -> jaxbc/data/law_reference.json),
the mpmath rigid-planar evaluator (tests/reference/rigid_planar.py) and the known limits.
"""

import json
import math
from pathlib import Path

import jax
import jax.numpy as jnp
import numpy as np
import pytest

import jaxbc
from jaxbc.quadrature import (
    QUADRATURE_SIZES,
    halfrange_gauss_hermite,
    phi_prime_quadrature,
)
from tests.reference import rigid_planar

REF = json.loads((Path(__file__).parents[1] / "jaxbc" / "data" / "law_reference.json").read_text())
COMBOS = [("wu", "planar"), ("rigid", "full"), ("wu", "full")]


def _exact(r, k):
    return np.asarray(jaxbc.exact.phi_prime_exact(jnp.asarray(r), jnp.asarray(k)))


def test_halfrange_rule_moments():
    t, w = halfrange_gauss_hermite(24)
    for j in range(0, 48, 5):
        exact = 2 ** ((j - 1) / 2) * math.gamma((j + 1) / 2)
        assert abs(np.sum(w * t**j) / exact - 1) < 1e-13


def test_rigid_planar_default_nodes_vs_exact():
    r = np.concatenate([[0.0, 1e-9, 1e-5, 1e-3, 0.01], np.logspace(-1.5, 3, 24)])
    k = np.logspace(-3, 3, 25)
    R, K = (a.ravel() for a in np.meshgrid(r, k))
    got = np.asarray(jax.jit(phi_prime_quadrature)(R, K))
    rel = np.abs(got / _exact(R, K) - 1)
    assert rel.max() < 1e-10, (rel.max(), R[rel.argmax()], K[rel.argmax()])


@pytest.mark.parametrize("law,kin", COMBOS)
def test_law_and_kinematics_vs_mpmath(law, kin):
    rows = [x for x in REF["values"] if x["law"] == law and x["kinematics"] == kin]
    r = np.array([float(x["r"]) for x in rows])
    k = np.array([float(x["k"]) for x in rows])
    ref = np.array([float(x["phi"]) for x in rows])
    got = np.asarray(
        jax.jit(lambda a, b: phi_prime_quadrature(a, b, law=law, kinematics=kin))(r, k)
    )
    rel = np.abs(got / ref - 1)
    assert rel.max() < 1e-8, (rel.max(), r[rel.argmax()], k[rel.argmax()])


@pytest.mark.parametrize("law,kin", COMBOS)
def test_gradients_vs_finite_differences_of_mpmath(law, kin):
    rows = [x for x in REF["grads"] if x["law"] == law and x["kinematics"] == kin]
    r = jnp.array([float(x["r"]) for x in rows])
    k = jnp.array([float(x["k"]) for x in rows])
    nu = jnp.full_like(r, 0.3)

    def f(a, b, c):
        if law == "rigid":
            return phi_prime_quadrature(a, b, law=law, kinematics=kin)
        # a law instance carries its own k = 3.5 mu (1 + e_w): mu = k/7 with e_w = 1
        return phi_prime_quadrature(a, law=jaxbc.WuEtAl(b / 7.0, 1.0, c), kinematics=kin)

    grads = jax.jit(jax.vmap(jax.grad(f, argnums=(0, 1, 2))))(r, k, nu)
    names = ("dr", "dk", "dnu") if law == "wu" else ("dr", "dk")
    for g, name in zip(grads, names, strict=False):
        ref = np.array([float(x[name]) for x in rows])
        assert np.all(np.isfinite(np.asarray(g)))
        assert np.abs(np.asarray(g) - ref).max() < 1e-7, (name, np.asarray(g), ref)


def test_rigid_planar_gradients_vs_mpmath():
    pts = [(0.0, 0.5), (0.2, 3.0), (2.0, 0.3), (30.0, 100.0)]
    r, k = (jnp.array(a) for a in zip(*pts, strict=True))
    gr, gk = jax.jit(jax.vmap(jax.grad(phi_prime_quadrature, argnums=(0, 1))))(r, k)
    for (rr, kk), a, b in zip(pts, np.asarray(gr), np.asarray(gk), strict=True):
        _, dr, dk = rigid_planar.phi_prime(rr, kk, dps=25)
        assert abs(a - float(dr)) < 1e-7 and abs(b - float(dk)) < 1e-7


def test_full_rigid_limit_at_r0():
    k = np.logspace(-3, 3, 31)
    c = 1 / np.sqrt(1 + k * k)
    expected = (2 / 7) * ((1 - c) / 2 + (k / 4) * (1 - k * c))
    got = np.asarray(phi_prime_quadrature(0.0, k, kinematics="full"))
    assert np.abs(got / expected - 1).max() < 1e-9


class _Saturating:
    """User law ``g = min(psi/c, 1)``: ``phi'(r, k; c) = (7/c) phi'_rigid(r, k c / 7)``.

    ``e_w = 1`` and ``mu = k/7`` give ``k = 3.5 mu (1 + e_w)``.
    """

    def __init__(self, c, sat=True, k=2.0):
        self.c, self.sat, self.mu, self.e_w = c, sat, k / 7.0, 1.0

    @property
    def k(self):
        return 3.5 * self.mu * (1.0 + self.e_w)

    @property
    def psi_breaks(self):
        return (self.c,)

    @property
    def psi_sat(self):
        return self.c if self.sat else None

    def g(self, psi):
        return jnp.minimum(psi / self.c, 1.0)


jax.tree_util.register_pytree_node(
    _Saturating,
    lambda s: ((s.c, s.mu), s.sat),
    lambda sat, ch: _Saturating(ch[0], sat, 7.0 * ch[1]),
)


@pytest.mark.parametrize("sat", [True, False])
def test_user_law_value_and_parameter_gradient(sat):
    r = np.array([0.0, 0.1, 1.0, 3.0, 8.0])
    k, c = 1.7, 5.0
    fn = lambda a, cc: phi_prime_quadrature(a, law=_Saturating(cc, sat, k), nodes=32)  # noqa: E731
    got = np.asarray(jax.jit(fn)(r, c))
    ref = 7 / c * _exact(r, k * c / 7)
    assert np.abs(got / ref - 1).max() < 1e-9
    if not sat:
        return
    # d phi'/dc against the mpmath evaluator of the rigid integral definition
    rr = jnp.array([0.0, 1.0, 3.0])
    g = jax.jit(jax.vmap(jax.grad(fn, argnums=1), (0, None)))(rr, c)
    for a, gi in zip(np.asarray(rr), np.asarray(g), strict=True):
        val, _, dk = rigid_planar.phi_prime(float(a), k * c / 7, dps=25)
        assert abs(gi - float(-7 / c**2 * val + (7 / c) * (k / 7) * dk)) < 1e-7


def test_user_law_through_effective_specularity_full():
    law = _Saturating(7.0, k=2.0)
    got = jaxbc.effective_specularity(0.0, law=law, kinematics="full")
    c = 1 / math.sqrt(5.0)
    assert abs(float(got) / ((2 / 7) * ((1 - c) / 2 + 0.5 * (1 - 2 * c))) - 1) < 1e-9


def test_bad_user_law():
    class Bad:
        mu, e_w = 1.0 / 7.0, 1.0  # k = 1

        def g(self, psi):
            return jnp.where(psi > 3.0, -1.0, psi / 7.0)

    with pytest.raises(ValueError, match="not finite or is negative"):
        phi_prime_quadrature(1.0, law=Bad())
    assert np.isnan(float(jax.jit(lambda r: phi_prime_quadrature(r, law=Bad()))(1.0)))


def test_nodes_outside_tables():
    with pytest.raises(ValueError, match=str(list(QUADRATURE_SIZES)).replace("[", r"\[")):
        phi_prime_quadrature(1.0, 1.0, nodes=23)
    with pytest.raises(ValueError, match=r"nodes=7 is not a shipped rule"):
        jaxbc.effective_specularity(1.0, 1.0, law="wu", nodes=7)
    with pytest.raises(ValueError, match=r"nodes=16.0 is not a shipped rule"):
        jaxbc.Quadrature(nodes=16.0)


def test_dispatch_and_symmetry():
    # auto picks quadrature where no closed form exists; phi' is even; r = inf and k = 0 give 0
    a = jaxbc.effective_specularity(jnp.array([1.3, -1.3, jnp.inf]), 2.0, law="wu")
    b = phi_prime_quadrature(1.3, 2.0, law="wu")
    # the dispatcher compiles its call, the direct call runs eagerly: equal to an ulp
    assert float(a[0]) == float(a[1]) == pytest.approx(float(b), rel=2.3e-16, abs=0)
    assert float(a[2]) == 0.0
    r, k = jnp.array([-0.0, 0.0]), jnp.array([2.0, 0.0])
    full = jaxbc.effective_specularity(r, k, kinematics="full")
    assert abs(float(full[0]) - 2 / 7 * ((1 - 5**-0.5) / 2 + 0.5 * (1 - 2 * 5**-0.5))) < 1e-12
    assert float(full[1]) == 0.0


@pytest.mark.parametrize("law,kin", [("rigid", "planar")] + COMBOS)
def test_float32_finite(law, kin):
    r = jnp.array([0.0, 1e-7, 1e-3, 0.3, 1.0, 4.0, 30.0, 1e3, jnp.inf], jnp.float32)
    k = jnp.array([1e-3, 0.1, 1.0, 10.0, 1e3], jnp.float32)
    R, K = (a.ravel() for a in jnp.meshgrid(r, k))
    f = jax.jit(lambda a, b: phi_prime_quadrature(a, b, law=law, kinematics=kin))
    val = f(R, K)
    assert val.dtype == jnp.float32 and bool(jnp.all(jnp.isfinite(val)))
    ref = np.asarray(f(R.astype(jnp.float64), K.astype(jnp.float64)))
    fin = np.isfinite(np.asarray(R))
    assert np.abs(np.asarray(val, np.float64)[fin] / ref[fin] - 1).max() < 2e-5
    if (law, kin) in (("rigid", "planar"), ("rigid", "full")):
        gr, gk = jax.jit(jax.vmap(jax.grad(f, argnums=(0, 1))))(R, K)
        assert bool(jnp.all(jnp.isfinite(gr) & jnp.isfinite(gk)))
