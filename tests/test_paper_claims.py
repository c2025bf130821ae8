"""The paper's claims as numbers (rigid-body law; the Wu et al. comparison needs quadrature)."""

import jax.numpy as jnp
import numpy as np

from jaxbc import effective_specularity, k_parameter


def test_phi_prime_rises_with_mu_and_e_n():
    r = jnp.asarray([0.0, 0.1, 0.5, 1.0, 3.0])[:, None, None]
    mu = jnp.linspace(0.05, 1.0, 12)[None, :, None]
    e_n = jnp.linspace(0.0, 1.0, 11)[None, None, :]
    phi = np.asarray(effective_specularity(r, k_parameter(mu, e_n)))
    assert np.all(np.diff(phi, axis=1) > 0)
    assert np.all(np.diff(phi, axis=2) > 0)


def test_no_sliding_limit_one_seventh():
    big = jnp.asarray([1e3, 1e6])
    np.testing.assert_allclose(effective_specularity(0.0, big), 1 / 7, rtol=1e-3)
    np.testing.assert_allclose(effective_specularity(0.5, 1e6), 1 / 7, rtol=1e-5)
    assert float(jnp.max(effective_specularity(jnp.linspace(0, 5, 50), 100.0))) <= 1 / 7


def test_all_sliding_limit():
    r = jnp.asarray([10.0, 100.0])
    np.testing.assert_allclose(
        effective_specularity(r, 1.0), 2 / (7 * np.sqrt(6 * np.pi) * r), rtol=1e-12
    )
