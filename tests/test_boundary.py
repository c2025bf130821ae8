"""Johnson–Jackson wall terms against Eq. 27–31 as printed, and Jenkins' limits."""

import math

import jax
import jax.numpy as jnp
import numpy as np
import pytest

import jaxbc

RHO, D_P, A_MAX = 2500.0, 1e-3, 0.65


def eq30_printed(phi, theta, alpha, u):
    return (
        phi
        * math.sqrt(3 * theta)
        * math.pi
        * RHO
        * alpha
        * abs(u)
        / (6 * A_MAX * (1 - (alpha / A_MAX) ** (1 / 3)))
    )


def eq29_printed(theta, alpha, e_w):
    return (
        0.25
        * math.pi
        * RHO
        * D_P**3
        * theta
        * (1 - e_w**2)
        * math.sqrt(3 * theta)
        / (D_P * ((A_MAX / alpha) ** (1 / 3) - 1))
        / (D_P**2 * (A_MAX / alpha) ** (2 / 3))
    )


@pytest.mark.parametrize("alpha", [0.05, 0.3, 0.6])
def test_wall_stress_and_dissipation_match_printed_equations(alpha):
    theta, u, e_w = 0.02, 0.4, 0.9
    s = jaxbc.collisional_wall_stress(u, theta, alpha, rho_p=RHO, alpha_max=A_MAX, phi=0.25)
    assert float(s) == pytest.approx(eq30_printed(0.25, theta, alpha, u), rel=1e-13)
    d = jaxbc.wall_dissipation(u, theta, alpha, rho_p=RHO, alpha_max=A_MAX, e_w=e_w)
    assert float(d) == pytest.approx(eq29_printed(theta, alpha, e_w), rel=1e-13)


def test_computed_phi_and_user_g0():
    theta, u, alpha = 0.02, 0.4, 0.3
    phi = float(jaxbc.specularity(u, theta, mu=0.3, e_w=0.9))
    s = jaxbc.collisional_wall_stress(u, theta, alpha, rho_p=RHO, alpha_max=A_MAX, mu=0.3, e_w=0.9)
    assert float(s) == pytest.approx(eq30_printed(phi, theta, alpha, u), rel=1e-13)
    g0 = 3.7
    s2 = jaxbc.collisional_wall_stress(u, theta, alpha, rho_p=RHO, alpha_max=A_MAX, phi=0.2, g0=g0)
    manual = math.pi * math.sqrt(3) / 6 * RHO * alpha * g0 / A_MAX * math.sqrt(theta) * 0.2 * u
    assert float(s2) == pytest.approx(manual, rel=1e-14)


def test_energy_flux_and_residuals():
    theta, u, alpha, e_w, phi = 0.02, 0.4, 0.3, 0.9, 0.2
    kw = dict(rho_p=RHO, alpha_max=A_MAX, e_w=e_w)
    # Eq. 29-30 written out here, with Bagnold's g0 (docs/model.md)
    contact = alpha / (A_MAX * (1.0 - (alpha / A_MAX) ** (1.0 / 3.0)))
    s_ref = np.pi * np.sqrt(3.0) / 6.0 * RHO * contact * np.sqrt(theta) * phi * u
    d_ref = np.pi * np.sqrt(3.0) / 4.0 * RHO * contact * (1.0 - e_w**2) * theta**1.5
    s = jaxbc.collisional_wall_stress(u, theta, alpha, rho_p=RHO, alpha_max=A_MAX, phi=phi)
    assert float(s) == pytest.approx(s_ref, rel=1e-14)
    assert float(jaxbc.wall_dissipation(u, theta, alpha, **kw)) == pytest.approx(d_ref, rel=1e-14)
    net = jaxbc.granular_energy_flux(u, theta, alpha, phi=phi, **kw)
    assert float(net) == pytest.approx(u * s_ref - d_ref, rel=1e-13)
    q_in = 1.234
    res = jaxbc.energy_flux_residual(u, theta, alpha, conductive_flux_into_flow=q_in, phi=phi, **kw)
    assert float(res) == pytest.approx(q_in - (u * s_ref - d_ref), rel=1e-13)
    traction = -0.75 * s_ref
    res = jaxbc.slip_residual(
        u, theta, alpha, traction=traction, rho_p=RHO, alpha_max=A_MAX, phi=phi
    )
    assert float(res) == pytest.approx(0.25 * s_ref, rel=1e-12)
    # u_slip = 0 with spin: finite stress, finite gradient (the product phi*u is used).
    f = lambda v: jaxbc.collisional_wall_stress(  # noqa: E731
        v, theta, alpha, rho_p=RHO, alpha_max=A_MAX, mu=0.3, e_w=e_w, d_p=D_P, dudn=50.0
    )
    assert bool(jnp.isfinite(f(0.0))) and bool(jnp.isfinite(jax.grad(f)(0.0)))


def test_stress_ratio_limits():
    """S/N -> mu for all sliding (Eq. 47); R -> k as r -> inf (docs/model.md)."""
    for mu, e_w in [(0.1, 0.9), (0.3, 0.7), (0.8, 1.0)]:
        k = 3.5 * mu * (1 + e_w)
        r = 1e4
        phi_p = jaxbc.effective_specularity(r, k)
        assert float(jaxbc.stress_ratio(r, phi_p, e_w)) == pytest.approx(mu, rel=1e-9)
        assert float(jaxbc.normalised_stress_ratio(r, phi_p, e_w)) == pytest.approx(k, rel=1e-9)
        assert float(jaxbc.jenkins_sliding_ratio(mu)) == mu
    r = np.array([0.0, 0.5, 1.0])
    np.testing.assert_allclose(jaxbc.jenkins_no_sliding_ratio(r, 0.9), 3 / 7 / 1.9 * r)


@pytest.mark.parametrize(
    "call,name",
    [
        (
            lambda: jaxbc.wall_dissipation(0.1, -1.0, 0.3, rho_p=RHO, alpha_max=A_MAX, e_w=0.9),
            "theta",
        ),
        (lambda: jaxbc.wall_dissipation(0.1, 0.1, 0.3, rho_p=RHO, alpha_max=A_MAX, e_w=1.1), "e_w"),
        (lambda: jaxbc.bagnold_g0(-0.1, A_MAX), "alpha"),
        (lambda: jaxbc.bagnold_g0(0.1, 1.5), "alpha_max"),
        (lambda: jaxbc.jenkins_no_sliding_ratio(1.0, 0.9, beta0=2.0), "beta0"),
        (lambda: jaxbc.collisional_wall_stress(0.1, 0.1, 0.3, rho_p=RHO, alpha_max=A_MAX), "phi"),
    ],
)
def test_bad_input(call, name):
    with pytest.raises(ValueError, match=name):
        call()


@pytest.mark.parametrize("dtype", [np.float64, np.float32], ids=["f64", "f32"])
def test_wall_terms_nan_under_jit_at_tiny_alpha_max(dtype):
    """Regression: under `jit`, `S`, `D` and the energy flux were NaN at `alpha = 0` for
    `alpha_max < 1e-19` (float32) / `1e-154` (float64): XLA rewrote the contact factor
    `(alpha/alpha_max) / ((alpha_max - alpha)/alpha_max / s)` as a product with `alpha_max^2`,
    which underflows (`0/0`).

    Reference, Eq. 29-30 on paper: the contact factor `alpha g0/alpha_max` is 0 at `alpha = 0`,
    so `S = D = 0` for every `u_slip`, `Theta` (with `u_slip = Theta = 0`, `r = 0/0` but
    `phi'` is bounded, so `S = 0` too); at `alpha = alpha_max/8`, `g0 = 1/(1 - 1/2) = 2` and the
    factor is `1/4` for any `alpha_max`.
    """
    kw = dict(rho_p=dtype(2500.0), e_w=dtype(0.5))
    mu = dtype(0.3)

    @jax.jit
    def terms(u, th, a, am):
        s = jaxbc.collisional_wall_stress(u, th, a, alpha_max=am, mu=mu, **kw)
        d = jaxbc.wall_dissipation(u, th, a, alpha_max=am, **kw)
        q = jaxbc.granular_energy_flux(u, th, a, alpha_max=am, mu=mu, **kw)
        return s, d, q, jaxbc.bagnold_g0(a, am)

    for am in (float(np.finfo(dtype).tiny), 1e-30, 1e-20, 0.6):
        for u, th in ((0.0, 0.0), (1.0, 0.0), (0.0, 1.0), (-2.0, 0.5)):
            args = (dtype(u), dtype(th), dtype(0.0), dtype(am))
            s, d, q, g0 = (float(t) for t in terms(*args))
            assert (s, d, q, g0) == (0.0, 0.0, 0.0, 1.0), (am, u, th)
        if am / 8 < float(np.finfo(dtype).tiny):  # alpha subnormal: XLA flushes it to 0
            continue
        th = dtype(0.01)
        a = dtype(am / 8)
        _, d, _, g0 = (float(t) for t in terms(dtype(0.0), th, a, dtype(am)))
        np.testing.assert_allclose(g0, 2.0, rtol=1e-6)
        expected = math.pi * math.sqrt(3) / 4 * 2500.0 * 0.25 * (1 - 0.25) * float(th) ** 1.5
        np.testing.assert_allclose(d, expected, rtol=1e-5)
