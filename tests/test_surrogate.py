"""The surrogate working expression (method="surrogate")."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from jaxbc import effective_specularity
from jaxbc.surrogate import load_surrogate, surrogate_errors
from tests.reference.rigid_planar import phi_prime as mp_phi_prime

#: bound on the Wu surrogate's max relative error, k <= 10 (shipped record: 9.9e-4)
WU_K10 = 1e-3


def test_error_against_exact_up_to_k10_and_k100():
    e = surrogate_errors(load_surrogate("rigid")["params"], n_k=60, n_s=120)
    assert e["k<=10"]["max_rel"] < 1e-3  # measured 5.3e-4
    assert e["k<=100"]["max_rel"] < 4e-3  # measured 2.9e-3


@pytest.mark.parametrize(
    ("r", "k"), [(0.0, 0.01), (0.3, 0.95), (0.9, 10.0), (5.0, 3.0), (40.0, 2.0)]
)
def test_spot_checks_against_mpmath(r, k):
    ref = float(mp_phi_prime(r, k, dps=20)[0])
    got = float(effective_specularity(r, k, method="surrogate"))
    assert got == pytest.approx(ref, rel=1e-3)


def test_limits_evenness_dtype_and_smoothness():
    f = lambda r, k: effective_specularity(r, k, method="surrogate")  # noqa: E731
    k = jnp.asarray([0.01, 1.0, 10.0])
    np.testing.assert_allclose(f(0.0, k), 2 * np.arctan(k) / (7 * np.pi), rtol=1e-3)
    big = 1e7
    np.testing.assert_allclose(f(big, k), 2 * k / (7 * np.sqrt(6 * np.pi) * big), rtol=1e-6)
    assert float(f(jnp.inf, 2.0)) == 0.0
    assert float(f(0.0, 0.0)) == 0.0
    np.testing.assert_array_equal(f(-0.7, k), f(0.7, k))
    assert f(jnp.float32(0.5), jnp.float32(2.0)).dtype == jnp.float32
    assert float(jax.grad(f)(0.0, 2.0)) == 0.0
    # no kink: derivative continuous across Eq. 43's branch point
    rs = jnp.linspace(0.01, 5.0, 2001)
    d = jax.vmap(jax.grad(f), in_axes=(0, None))(rs, 1.0)
    assert np.max(np.abs(np.diff(np.asarray(d)))) < 1e-3
    assert np.all(np.isfinite(np.asarray(jax.grad(f, argnums=1)(0.3, k[1]))))


@pytest.mark.parametrize("law", ["rigid", "wu"])
def test_no_pole_over_the_coefficient_range(law):
    C = np.asarray(load_surrogate(law)["params"]["C"])
    m = (C.shape[0] + 1) // 2
    X, Z = np.meshgrid(np.linspace(0, 1, 401), np.geomspace(1e-8, 1e6, 600), indexing="ij")
    c = [np.polynomial.polynomial.polyval(X, C[i]) for i in range(C.shape[0])]
    den = 1 + sum(c[m + j] * Z ** (j + 1) for j in range(m - 1)) + c[m - 1] * Z**m
    num = 1 + sum(c[j] * Z ** (j + 1) for j in range(m))
    assert den.min() > 0.5 and num.min() > 0.5


# ---- Wu et al. (fitted to method="quadrature"; scripts/make_surrogates.py wu)


def test_wu_surrogate_error_against_quadrature():

    rec = load_surrogate("wu")
    e = surrogate_errors(rec["params"], law="wu", method="quadrature", n_k=50, n_s=100)
    assert e["k<=10"]["max_rel"] < WU_K10
    # fitted on k <= 10 only: beyond, Wu's phi' peaks (k = 6.5) and falls to 0.094, and the
    # surrogate extrapolates badly (about 11% at k = 100)
    assert e["k<=100"]["max_rel"] < 0.15


def test_wu_surrogate_registered_limits_and_no_pole():

    r = jnp.asarray([0.0, 0.3, 1.0, 3.0, 20.0])[:, None]
    k = jnp.asarray([0.01, 0.5, 2.0, 6.5, 10.0])[None, :]
    sur = effective_specularity(r, k, law="wu", method="surrogate")
    ref = effective_specularity(r, k, law="wu", method="quadrature")
    np.testing.assert_allclose(sur, ref, rtol=WU_K10)
    big = 1e7
    np.testing.assert_allclose(
        effective_specularity(big, k[0], law="wu", method="surrogate"),
        2 * k[0] / (7 * np.sqrt(6 * np.pi) * big),
        rtol=1e-6,
    )
    assert float(effective_specularity(jnp.inf, 2.0, law="wu", method="surrogate")) == 0.0
    np.testing.assert_array_equal(
        effective_specularity(-0.7, k[0], law="wu", method="surrogate"),
        effective_specularity(0.7, k[0], law="wu", method="surrogate"),
    )
