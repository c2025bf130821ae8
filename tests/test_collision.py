"""Single collisions: conservation of angular momentum about the contact point, Eq. 15–26."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from jaxbc import RigidBody, WuEtAl


@pytest.mark.parametrize("law", [RigidBody(0.3, 0.9), WuEtAl(0.35, 1.0), WuEtAl(0.1, 0.5, nu=0.25)])
def test_contact_angular_momentum_conserved(law):
    """No torque about the contact point: c_t + (2/5) R omega is unchanged (I = 2mR^2/5)."""
    rng = np.random.default_rng(0)
    c_n = rng.uniform(0.1, 2, 200)
    c_t = rng.normal(0, 2, 200)
    spin = rng.normal(0, 1, 200)
    _, c_tr, spin_r = law.rebound(c_n, c_t, spin)
    np.testing.assert_allclose(c_tr + 0.4 * spin_r, c_t + 0.4 * spin, rtol=1e-13, atol=1e-14)


def test_rigid_no_sliding_and_sliding_branches():
    law = RigidBody(0.3, 0.9)
    k = 3.5 * 0.3 * 1.9
    c_n, spin = 1.0, 0.2
    # No sliding (|c~_t| <= k c_n, Eq. 15): contact point ends at rest, Eq. 16–17.
    c_t = spin + 0.9 * k
    cnr, ctr, sr = law.rebound(c_n, c_t, spin)
    assert float(ctr - sr) == pytest.approx(0.0, abs=1e-15)
    assert float(ctr) == pytest.approx(5 / 7 * c_t + 2 / 7 * spin, rel=1e-15)
    assert float(cnr) == pytest.approx(-0.9)
    # Sliding (Eq. 18–19): Coulomb impulse mu (1+e_w) c_n.
    c_t = spin + 1.1 * k
    _, ctr, _ = law.rebound(c_n, c_t, spin)
    assert float(c_t - ctr) == pytest.approx(0.3 * 1.9 * c_n, rel=1e-15)
    # Eq. 20 for e_t, both branches.
    for c_t in (0.5, 3.0):
        theta_i = np.arctan2(c_t, c_n)
        slip = c_t - spin
        if abs(slip) <= k * c_n:
            eq20 = 5 / 7 + 2 / 7 * spin / c_t
        else:
            eq20 = 1 - np.sign(slip) * 0.3 * 1.9 / np.tan(theta_i)
        assert float(law.tangential_restitution(c_n, c_t, spin)) == pytest.approx(eq20, rel=1e-14)


def test_wu_impulse_ratio_eq21_23():
    law = WuEtAl(0.35, 1.0)
    kappa = 2 * (1 - 0.3) / (2 - 0.3)
    assert float(law.psi_crit) == pytest.approx((7 * kappa - 1) / kappa)
    assert float(law.psi_crit) == pytest.approx(5.786, abs=5e-4)
    below = float(law.g(law.psi_crit - 1e-9))
    assert below == pytest.approx(0.9955, abs=5e-4)
    assert float(law.g(6.0)) == 1.0
    psi = jnp.linspace(-8, 8, 33)
    np.testing.assert_array_equal(law.g(psi), law.g(-psi))  # even (Eq. 21 extended)
    p = 2.0
    assert float(law.g(p)) == pytest.approx(-0.0074 * p**3 + 0.0563 * p**2 + 0.094 * p)
    # Eq. 25: Psi_cr odd in psi.
    np.testing.assert_allclose(law.rebound_patch_velocity(psi), -law.rebound_patch_velocity(-psi))


def test_wu_e_t_eq24():
    law = WuEtAl(0.35, 0.8)
    c_n, c_t = 1.0, 0.4
    psi = 2 * (c_t / c_n) / ((1 + 0.8) * 0.35)
    eq24 = 1 - np.sign(psi) * float(law.g(psi)) * (1 + 0.8) * 0.35 * c_n / c_t
    assert float(law.tangential_restitution(c_n, c_t)) == pytest.approx(eq24, rel=1e-14)


def test_laws_are_pytrees_grad_and_vmap():
    f = lambda law: law.tangential_impulse(1.0, 2.0, 0.0)  # noqa: E731
    g = jax.grad(f)(RigidBody(0.1, 0.5))
    assert float(g.mu) == pytest.approx(1.5)  # sliding: mu (1+e_w) c_n
    laws = RigidBody(jnp.array([0.1, 0.2]), jnp.array([0.5, 0.9]))
    out = jax.vmap(lambda law: law.tangential_impulse(1.0, 2.0))(laws)
    np.testing.assert_allclose(out, [0.15, 0.38])
    assert float(jax.jit(f)(WuEtAl(0.3, 0.9))) > 0


@pytest.mark.parametrize(
    "make,msg",
    [
        (lambda: RigidBody(-0.1, 0.5), "mu"),
        (lambda: RigidBody(0.1, 1.5), "e_w"),
        (lambda: WuEtAl(0.1, 0.5, nu=1.0), "nu"),
    ],
)
def test_bad_parameters_raise(make, msg):
    with pytest.raises(ValueError, match=msg):
        make()


@pytest.mark.parametrize("law_type", [RigidBody, WuEtAl])
def test_law_nan_at_frictionless_wall_and_grazing_contact(law_type):
    # before: mu = 0 gave psi = 0/0 (NaN impulse) for c~_t = 0, and NaN gradients everywhere;
    # c_n = 0 NaN gradients. On paper both are all-sliding limits: M_t/m = mu (1 + e_w) c_n
    # sign(c~_t) -> 0, with dM/dmu = (1 + e_w) c_n sign(c~_t) and dM/dc_n = mu (1 + e_w) sign.
    e_w = 0.9
    for c_t, spin in [(0.5, 0.0), (0.5, 0.5), (-2.0, 0.1), (0.0, 0.0)]:
        s = np.sign(c_t - spin)
        f = lambda m, cn, c_t=c_t, spin=spin: law_type(m, e_w).tangential_impulse(cn, c_t, spin)  # noqa: E731
        assert float(f(0.0, 1.0)) == 0.0
        dmu = jax.grad(f, argnums=0)(0.0, 1.0)
        assert float(dmu) == pytest.approx((1 + e_w) * s, rel=1e-15)
        assert float(f(0.3, 0.0)) == 0.0
        dcn = jax.grad(f, argnums=1)(0.3, 0.0)
        assert float(dcn) == pytest.approx(0.3 * (1 + e_w) * s, rel=1e-15)
        assert float(law_type(0.0, e_w).impulse_ratio(1.0, c_t, spin)) == 0.0
        _, ctr, sr = law_type(0.0, e_w).rebound(1.0, c_t, spin)
        assert float(ctr) == c_t and float(sr) == spin  # no friction: nothing changes


def test_wu_nan_gradient_at_huge_psi():
    # before: the cubic of Eq. 21 overflowed at psi ~ 1e100 and its discarded branch gave a
    # NaN gradient; beyond psi_crit g = 1, so dM/dc_t = 0 and dM/dmu = (1 + e_w) c_n
    law = WuEtAl(0.3, 0.9)
    assert float(jax.grad(lambda c: law.tangential_impulse(1.0, c))(1e300)) == 0.0
    g = jax.grad(lambda m: WuEtAl(m, 0.9).tangential_impulse(1.0, 1e300))(0.3)
    assert float(g) == pytest.approx(1.9, rel=1e-15)


@pytest.mark.parametrize("law", [RigidBody(0.3, 0.9), WuEtAl(0.3, 0.9)])
def test_nan_velocity_gives_a_plausible_impulse_ratio(law):
    # a NaN input must give NaN (the guard for k c_n = 0 must not turn NaN into a number)
    for args in [(np.nan, 0.5, 0.0), (1.0, np.nan, 0.0), (1.0, 0.5, np.nan)]:
        for f in (law.impulse_ratio, law.tangential_impulse):
            assert np.isnan(float(f(*args)))
        assert not bool(law.slides(*args))  # a boolean: NaN is not "slides"
    assert np.isnan(float(law.g(np.nan)))


@pytest.mark.parametrize("dtype", [np.float64, np.float32], ids=["f64", "f32"])
@pytest.mark.parametrize("law_cls", [RigidBody, WuEtAl])
def test_tangential_impulse_gradient_nan_at_tiny_normal_impulse(law_cls, dtype):
    """Regression: `d M_t/d mu` was NaN where `k c_n` is tiny but nonzero (`psi = 7|c~_t|/(k
    c_n)` overflowed, or its derivative `-psi/(k c_n)` did: `0 * inf`).

    Reference, on paper. Sliding (`psi` beyond `psi_crit`): `M_t = mu (1+e_w) c_n sign(c~_t)`,
    so `dM_t/dmu = (1+e_w) c_n sign`, `dM_t/dc_n = mu (1+e_w) sign`, `dM_t/dc_t = 0`. Rigid
    body without sliding (`psi < 7`): `M_t = (2/7) c~_t`, `dM_t/dc_t = 2/7`, `dM_t/dmu = 0`.
    """
    tiny = float(np.finfo(dtype).tiny)
    big = float(np.finfo(dtype).max) ** 0.25
    e_w = 0.5

    def m_t(c_n, c_t, mu):
        return law_cls(mu, dtype(e_w)).tangential_impulse(c_n, c_t, dtype(0.0))

    grad = jax.jit(jax.grad(m_t, argnums=(0, 1, 2)))
    sliding = [(1e10 * tiny, 5.0, 1e-8), (big, -1e-3 * big, 1e-3 / big), (1.0, 7.0, 100 * tiny)]
    for c_n, c_t, mu in sliding:
        args = [dtype(c_n), dtype(c_t), dtype(mu)]
        sign = np.sign(c_t)
        d_cn, d_ct, d_mu = (float(g) for g in grad(*args))
        value = float(m_t(*args))
        np.testing.assert_allclose(value, mu * (1 + e_w) * c_n * sign, rtol=1e-5)
        np.testing.assert_allclose(d_mu, (1 + e_w) * float(args[0]) * sign, rtol=1e-5)
        np.testing.assert_allclose(d_cn, float(args[2]) * (1 + e_w) * sign, rtol=1e-5)
        assert d_ct == 0.0
    if law_cls is RigidBody:
        # no sliding at tiny scales: k c_n = 3.5 * 0.3 * 1.5 * c_n, |c~_t| = 0.1 c_n
        for c_n in (1e3 * tiny, 1e-10, 1.0):
            args = [dtype(c_n), dtype(0.1 * c_n), dtype(0.3)]
            d_cn, d_ct, d_mu = (float(g) for g in grad(*args))
            np.testing.assert_allclose(float(m_t(*args)), 2 / 7 * float(args[1]), rtol=1e-5)
            np.testing.assert_allclose(d_ct, 2 / 7, rtol=1e-5)
            # 0 on paper; rounding of psi = 7|c~_t|/(k c_n) leaves ~eps of the natural scales
            # M_t/c_n and M_t/mu
            eps = float(np.finfo(dtype).eps)
            assert abs(d_cn) <= 100 * eps * 0.1 and abs(d_mu) <= 100 * eps * 0.1 * c_n / 0.3


@pytest.mark.parametrize("dtype", [np.float64, np.float32], ids=["f64", "f32"])
def test_tangential_restitution_nan_at_zero_tangential_velocity(dtype):
    """Regression: `e_t = 1 - M_t/c_t` was `0/0 = NaN` at `c_t = 0` without spin.

    Reference, on paper: as `c_t -> 0`, `psi -> 0` and `M_t = (2k/7) c_n g(psi) -> 2 g'(0) c_t`,
    so `e_t -> 1 - 2 g'(0)`: 5/7 for the rigid body (Eq. 20, no sliding), `1 - 2 c1` for Wu
    et al. (Eq. 24, `c1 = 0.094`); 1 on a frictionless wall (`k = 0`).
    """
    cases = [
        (RigidBody(dtype(0.3), dtype(0.9)), 5 / 7),
        (WuEtAl(dtype(0.3), dtype(0.9)), 1 - 2 * 0.094),
        (RigidBody(dtype(0.0), dtype(0.9)), 1.0),
    ]
    for law, limit in cases:
        f = jax.jit(law.tangential_restitution)
        for c_n in (1e-30, 1.0, 1e30):
            out = float(f(dtype(c_n), dtype(0.0), dtype(0.0)))
            np.testing.assert_allclose(out, limit, rtol=1e-6)
        # the limit agrees with e_t at a small nonzero c_t
        near = float(f(dtype(1.0), dtype(1e-6), dtype(0.0)))
        np.testing.assert_allclose(near, limit, rtol=1e-5)
