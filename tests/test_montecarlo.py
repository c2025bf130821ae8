"""Monte Carlo sampler against the quadrature (independent: particle-by-particle collisions)."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from jaxbc.montecarlo import effective_specularity_mc
from jaxbc.quadrature import phi_prime_quadrature

POINTS = [(0.0, 1.0), (0.4, 0.5), (1.5, 4.0)]


@pytest.mark.parametrize("law", ["rigid", "wu"])
@pytest.mark.parametrize("kin", ["planar", "full"])
def test_mc_agrees_with_quadrature(law, kin):
    run = jax.jit(
        lambda key, r, k: effective_specularity_mc(
            key, r, k, law=law, kinematics=kin, n_samples=1_000_000
        )
    )
    for i, (r, k) in enumerate(POINTS):
        est, err = run(jax.random.PRNGKey(100 + i), r, k)
        q = float(phi_prime_quadrature(r, k, law=law, kinematics=kin))
        assert 0 < float(err) < 2e-4
        assert abs(float(est) - q) < 4 * float(err), (law, kin, r, k, float(est), float(err), q)


def test_mc_full_rigid_limit_and_float32():
    k = 2.0
    c = 1 / np.sqrt(1 + k * k)
    exact = (2 / 7) * ((1 - c) / 2 + (k / 4) * (1 - k * c))
    est, err = effective_specularity_mc(
        jax.random.PRNGKey(7),
        jnp.float32(0.0),
        jnp.float32(k),
        kinematics="full",
        n_samples=400_000,
    )
    assert est.dtype == jnp.float32 and np.isfinite(float(est)) and np.isfinite(float(err))
    assert abs(float(est) - exact) < 4 * float(err)


def test_mc_errors():
    with pytest.raises(ValueError, match="k is required"):
        effective_specularity_mc(jax.random.PRNGKey(0), 1.0, law="rigid")
    with pytest.raises(ValueError, match=r"k must lie in \[0, inf\]; got -1.0"):
        effective_specularity_mc(jax.random.PRNGKey(0), 1.0, -1.0)
