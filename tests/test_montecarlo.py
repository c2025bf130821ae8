"""Monte Carlo method against the quadrature (independent: particle-by-particle collisions)."""

import math

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from jaxbc import MonteCarlo, effective_specularity
from jaxbc.methods import Estimate
from jaxbc.quadrature import phi_prime_quadrature

POINTS = [(0.0, 1.0), (0.4, 0.5), (1.5, 4.0)]


@pytest.mark.parametrize("law", ["rigid", "wu"])
@pytest.mark.parametrize("kin", ["planar", "full"])
def test_mc_agrees_with_quadrature(law, kin):
    # arrays of r and k in one call, the method passed through jit as a pytree
    r, k = (np.array(c) for c in zip(*POINTS, strict=True))
    run = jax.jit(lambda mc, r, k: mc.estimate(r, k, law=law, kinematics=kin))
    est, err = run(MonteCarlo(jax.random.PRNGKey(100), n_samples=1_000_000), r, k)
    assert est.shape == err.shape == (3,)
    q = np.asarray(phi_prime_quadrature(r, k, law=law, kinematics=kin))
    for i in range(3):
        assert 0 < float(err[i]) < 2e-4
        assert abs(float(est[i]) - q[i]) < 4 * float(err[i]), (law, kin, r[i], k[i], est, err, q)


def test_mc_full_rigid_limit_and_float32():
    k = 2.0
    c = 1 / np.sqrt(1 + k * k)
    exact = (2 / 7) * ((1 - c) / 2 + (k / 4) * (1 - k * c))
    mc = MonteCarlo(jax.random.PRNGKey(7), n_samples=400_000)
    est, err = mc.estimate(jnp.float32(0.0), jnp.float32(k), kinematics="full")
    assert est.dtype == jnp.float32 and np.isfinite(float(est)) and np.isfinite(float(err))
    assert abs(float(est) - exact) < 4 * float(err)


def test_mc_called_like_every_method():
    # called, through effective_specularity, and as the value of estimate: one number; k = 0
    # (no friction, no tangential impulse) is exactly 0 +- 0
    mc = MonteCarlo(jax.random.key(3), n_samples=1000)
    r = np.array([[0.3], [2.0]])
    k = np.array([0.0, 1.0, 5.0])
    got = mc.estimate(r, k, law="wu", kinematics="full")
    assert isinstance(got, Estimate) and got.value.shape == got.stderr.shape == (2, 3)
    called = mc(r, k, law="wu", kinematics="full")
    by_name = effective_specularity(r, k, law="wu", kinematics="full", method=mc)
    assert np.array_equal(np.asarray(called), np.asarray(by_name))
    np.testing.assert_allclose(np.asarray(called), np.asarray(got.value), rtol=1e-13, atol=0)
    assert np.all(np.asarray(got.value)[:, 0] == 0) and np.all(np.asarray(got.stderr)[:, 0] == 0)
    assert np.all(np.asarray(got.stderr)[:, 1:] > 0)


def test_mc_stderr_is_the_spread_of_independent_estimates():
    # 32 independent keys (vmap over the method): their spread is the stated standard error
    # (the sample standard deviation of 32 values is within 30% of sigma at 2.7 sigma)
    keys = jax.random.split(jax.random.key(11), 32)
    est, err = jax.jit(
        jax.vmap(lambda key: MonteCarlo(key, n_samples=20_000).estimate(0.7, 2.0, law="wu"))
    )(keys)
    spread = float(np.std(np.asarray(est), ddof=1))
    assert 0.7 < spread / float(np.mean(np.asarray(err))) < 1.3
    q = float(phi_prime_quadrature(0.7, 2.0, law="wu"))
    assert abs(float(np.mean(np.asarray(est))) - q) < 4 * spread / math.sqrt(32)


@pytest.mark.parametrize("r", [0.5, 1.5])  # the likelihood-ratio and the antithetic estimator
def test_mc_gradient_is_finite_and_unbiased(r):
    # with its key fixed the estimate is a smooth sum over the collisions: its derivative (the
    # pathwise estimator) is finite, and the mean over independent keys is the quadrature's
    # derivative within 4 standard errors of that mean
    k = 1.0
    keys = jax.random.split(jax.random.key(5), 32)

    def grad_one(key):
        mc = MonteCarlo(key, n_samples=50_000)
        return jax.grad(lambda a, b: mc(a, b, kinematics="full"), argnums=(0, 1))(r, k)

    dr, dk = (np.asarray(d) for d in jax.jit(jax.vmap(grad_one))(keys))
    ref = jax.grad(
        lambda a, b: effective_specularity(a, b, kinematics="full", method="quadrature"),
        argnums=(0, 1),
    )(r, k)
    for got, want in ((dr, ref[0]), (dk, ref[1])):
        assert np.all(np.isfinite(got))
        se = np.std(got, ddof=1) / math.sqrt(len(got))
        assert abs(np.mean(got) - float(want)) < 4 * se, (r, np.mean(got), se, float(want))
    mc = MonteCarlo(jax.random.key(6), n_samples=2000)
    hess = jax.hessian(lambda x: mc(x[0], x[1], law="wu"))(jnp.array([r, k]))
    assert np.all(np.isfinite(np.asarray(hess)))


def test_mc_errors():
    key = jax.random.PRNGKey(0)
    with pytest.raises(ValueError, match="k is required"):
        MonteCarlo(key, n_samples=1000)(1.0, law="rigid")
    with pytest.raises(ValueError, match=r"k must lie in \[0, inf\]; got -1.0"):
        MonteCarlo(key, n_samples=1000).estimate(1.0, -1.0)
    for bad in (0, -4, 2, 2.5, 1e6, True, "1000"):
        with pytest.raises(ValueError, match=r"n_samples must be an integer >= 4"):
            MonteCarlo(key, n_samples=bad)
    for bad in (0, np.zeros(2), jax.random.split(key, 2), None):
        with pytest.raises(ValueError, match="key must be one jax.random key"):
            MonteCarlo(bad)
    shapes = r"r \(shape \(2,\)\) and k \(shape \(3,\)\) do not broadcast"
    with pytest.raises(ValueError, match=shapes):
        MonteCarlo(key, n_samples=1000).estimate(np.zeros(2), np.ones(3))
