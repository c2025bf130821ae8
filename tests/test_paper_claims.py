"""The paper's claims as numbers: rigid body (exact) and Wu et al. (quadrature)."""

import jax.numpy as jnp
import numpy as np

from jaxbc import effective_specularity, k_parameter


def test_phi_prime_rises_with_mu_and_e_n():
    r = jnp.asarray([0.0, 0.1, 0.5, 1.0, 3.0])[:, None, None]
    mu = jnp.linspace(0.05, 1.0, 12)[None, :, None]
    e_w = jnp.linspace(0.0, 1.0, 11)[None, None, :]
    phi = np.asarray(effective_specularity(r, k_parameter(mu, e_w)))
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


# ---- Wu et al. against the rigid body (method="quadrature", planar kinematics as in the paper)

R_GRID = np.concatenate([[0.0], np.geomspace(1e-3, 100.0, 200)])
# phi' depends on k only (nu = 0.3 fixed); the instance's own mu, e_w are not used
#: max over r of |phi'_Wu / phi'_rigid - 1| reaches 20% at k = 3.01 (measured)
K_20 = 3.01


def _max_difference(*ks):
    """max over r of |phi'_Wu / phi'_rigid - 1| for each k of each group (one call per law)."""
    groups = [np.atleast_1d(np.asarray(k, np.float64)) for k in ks]
    k = jnp.asarray(np.concatenate(groups))[:, None]
    wu = np.asarray(effective_specularity(R_GRID[None, :], k, law="wu", method="quadrature"))
    rigid = np.asarray(effective_specularity(R_GRID[None, :], k))
    d = np.max(np.abs(wu / rigid - 1.0), axis=1)
    return np.split(d, np.cumsum([len(g) for g in groups])[:-1])


def test_wu_and_rigid_differ_by_under_20_percent_where_k_below_3():
    """The paper: 'the difference is less than 20% for mu < 1'. As numbers: under 20% for all
    r exactly when k = 3.5 mu (1 + e_w) < 3.01, i.e. mu (1 + e_w) < 0.86: for every e_w in
    [0, 1] when mu <= 0.43, for e_w < 0.86/mu - 1 when 0.43 < mu < 0.86, for no e_w when
    mu >= 0.86. Where it fails with mu < 1 (k up to 7) it exceeds 20% only slightly (21.7%)."""
    e = np.linspace(0.0, 1.0, 11)
    fig6 = [(0.1, 0.9), (0.2, 0.9), (0.3, 0.9), (0.4, 0.9), (0.3, 0.5), (0.3, 1.0)]
    d, d305, d_fig6, d43, d6, d95, d_hi = _max_difference(
        [0.05, 0.3, 1.0, 2.0, 2.9, 3.0],
        3.05,
        [k_parameter(mu, e_w) for mu, e_w in fig6],
        k_parameter(0.43, e),
        k_parameter(0.6, e),
        k_parameter(0.95, e),
        np.linspace(3.0, 7.0, 9),
    )
    assert np.all(d < 0.20)
    assert np.all(np.diff(d) > 0)  # grows with k (with mu and e_w)
    assert d305[0] > 0.20
    assert np.all(d_fig6 < 0.20)  # all the cases of Fig. 6 (mu <= 0.4, e_w in [0.5, 1])
    # mu = 0.43: every e_w; mu = 0.6: e_w < 0.43 only; mu = 0.95: none
    assert np.all(d43 < 0.20)
    assert np.all(d6[e < 0.43] < 0.20) and np.all(d6[e > 0.45] > 0.20)
    assert np.all(d95 > 0.20) and d95.max() < 0.22
    assert d_hi.max() < 0.22  # anywhere with mu < 1 (k < 7): under 22%


def test_wu_phi_prime_rises_with_mu_and_e_n_up_to_k_6_4():
    """As for the rigid body, phi' of Wu et al. rises with mu and e_w, but only while
    k = 3.5 mu (1 + e_w) < 6.4 (mu (1 + e_w) < 1.8): phi'(0, k) peaks at k = 6.5 (0.1489, above
    the rigid 1/7) and then falls to its no-sliding limit 0.094 (test_wu_limits)."""
    r = jnp.asarray([0.0, 0.1, 0.5, 1.0, 3.0])[:, None, None]
    mu = jnp.linspace(0.05, 0.9, 12)[None, :, None]  # k <= 6.3
    e_w = jnp.linspace(0.0, 1.0, 11)[None, None, :]
    phi = np.asarray(effective_specularity(r, k_parameter(mu, e_w), law="wu", method="quadrature"))
    assert np.all(np.diff(phi, axis=1) > 0)
    assert np.all(np.diff(phi, axis=2) > 0)
    at0 = np.asarray(
        effective_specularity(0.0, jnp.asarray([6.0, 6.5, 8.0]), law="wu", method="quadrature")
    )
    assert at0[1] > 1 / 7 and at0[1] > at0[0] and at0[2] < at0[1]


def test_wu_limits():
    # no sliding (k -> inf): g ~ 0.094 psi, so phi'(0) -> 0.094 (not the rigid 1/7)
    np.testing.assert_allclose(
        effective_specularity(0.0, 1e6, law="wu", method="quadrature"), 0.094, rtol=1e-3
    )
    # all sliding (r -> inf): the same 2k / (7 sqrt(6 pi) r) as the rigid body
    r = jnp.asarray([30.0, 100.0])
    np.testing.assert_allclose(
        effective_specularity(r, 1.0, law="wu", method="quadrature"),
        2 / (7 * np.sqrt(6 * np.pi) * r),
        rtol=1e-6,
    )
