"""phi with and without spin (Eq. 45–46), the dispatcher, and bad input."""

import math

import jax
import jax.numpy as jnp
import numpy as np
import pytest

import jaxbc
from tests.reference.rigid_planar import phi_prime as reference


def test_specularity_without_spin_is_phi_prime_of_r():
    u, theta, mu, e_w = 0.3, 0.02, 0.3, 0.9
    r = u / math.sqrt(3 * theta)
    ref = float(reference(r, 3.5 * mu * (1 + e_w), dps=30)[0])
    assert float(jaxbc.specularity(u, theta, mu=mu, e_w=e_w)) == pytest.approx(ref, rel=1e-13)
    assert float(jaxbc.specularity(-u, theta, mu=mu, e_w=e_w)) == pytest.approx(ref, rel=1e-13)


def test_spin_correction_eq46():
    u_sl, theta, mu, e_w, d_p, dudn = 0.3, 0.02, 0.3, 0.9, 2e-3, 40.0
    u = u_sl - d_p / 2 * dudn / 2  # u = u_sl - R omega, omega = du/dn / 2 (Eq. 45)
    ref_phi_p = float(reference(u / math.sqrt(3 * theta), 3.5 * mu * 1.9, dps=30)[0])
    got = float(jaxbc.specularity(u_sl, theta, mu=mu, e_w=e_w, d_p=d_p, dudn=dudn))
    # Eq. 46: phi = (1 - R/(2 u_sl) du/dn) phi'
    assert got == pytest.approx((1 - d_p / 2 / (2 * u_sl) * dudn) * ref_phi_p, rel=1e-13)


def test_zero_slip_with_spin_product_is_finite():
    kw = dict(mu=0.3, e_w=0.9, d_p=2e-3, dudn=40.0)
    prod = jaxbc.specularity_times_slip(0.0, 0.02, **kw)
    u = -2e-3 / 4 * 40.0
    ref = float(reference(u / math.sqrt(0.06), 3.5 * 0.3 * 1.9, dps=30)[0]) * u
    assert float(prod) == pytest.approx(ref, rel=1e-13)
    assert bool(jnp.isinf(jaxbc.specularity(0.0, 0.02, **kw)))  # phi itself diverges
    g = jax.grad(lambda s: jaxbc.specularity_times_slip(s, 0.02, **kw))(0.0)
    assert bool(jnp.isfinite(g))


def test_theta_zero_limit_and_u_zero():
    assert float(jaxbc.specularity(0.5, 0.0, mu=0.3, e_w=0.9)) == 0.0  # r -> inf
    phi0 = 2 * math.atan(3.5 * 0.3 * 1.9) / (7 * math.pi)
    assert float(jaxbc.specularity(0.0, 0.1, mu=0.3, e_w=0.9)) == pytest.approx(phi0, rel=1e-14)
    assert float(jaxbc.specularity(0.0, 0.0, mu=0.3, e_w=0.9)) == pytest.approx(phi0, rel=1e-14)
    gr = jax.grad(lambda t: jaxbc.specularity(0.2, t, mu=0.3, e_w=0.9))(1e-3)
    assert bool(jnp.isfinite(gr))


def test_grad_in_every_argument_and_vmap():
    f = lambda u, t, mu, e, d, g: jaxbc.specularity(u, t, mu=mu, e_w=e, d_p=d, dudn=g)  # noqa: E731
    grads = jax.grad(f, argnums=tuple(range(6)))(0.3, 0.02, 0.3, 0.9, 2e-3, 40.0)
    assert all(bool(jnp.isfinite(g)) for g in grads)
    # d phi/d mu by central differences of the closed form (independent of autodiff).
    h = 1e-6
    fd = (f(0.3, 0.02, 0.3 + h, 0.9, 2e-3, 40.0) - f(0.3, 0.02, 0.3 - h, 0.9, 2e-3, 40.0)) / (2 * h)
    assert float(grads[2]) == pytest.approx(float(fd), rel=1e-7)
    batch = jax.vmap(lambda u: jaxbc.specularity(u, 0.02, mu=0.3, e_w=0.9))(jnp.linspace(0, 1, 5))
    assert batch.shape == (5,)
    phi_jit = jax.jit(lambda r, k: jaxbc.effective_specularity(r, k))(jnp.ones((2, 3)), 2.0)
    assert phi_jit.shape == (2, 3)


def test_float32_follows_input_dtype():
    out = jaxbc.effective_specularity(jnp.float32(0.4), jnp.float32(2.0))
    assert out.dtype == jnp.float32
    out = jaxbc.specularity(jnp.float32(0.4), jnp.float32(0.01), mu=0.3, e_w=0.9)
    assert out.dtype == jnp.float32


def test_law_instance_supplies_k():
    law = jaxbc.RigidBody(0.3, 0.9)
    assert float(jaxbc.effective_specularity(0.5, law=law)) == pytest.approx(
        float(jaxbc.effective_specularity(0.5, 3.5 * 0.3 * 1.9)), rel=1e-15
    )


@pytest.mark.parametrize(
    "call,name",
    [
        (lambda: jaxbc.effective_specularity(0.5, -1.0), "k"),
        (lambda: jaxbc.specularity(0.5, -0.1, mu=0.3, e_w=0.9), "theta"),
        (lambda: jaxbc.specularity(0.5, 0.1, mu=-0.3, e_w=0.9), "mu"),
        (lambda: jaxbc.specularity(0.5, 0.1, mu=0.3, e_w=1.2), "e_w"),
        (lambda: jaxbc.specularity(0.5, 0.1, mu=0.3, e_w=-0.1), "e_w"),
        (lambda: jaxbc.specularity(0.5, 0.1, mu=0.3, e_w=0.9, d_p=0.0, dudn=1.0), "d_p"),
        (lambda: jaxbc.effective_specularity(0.5, 1.0, method="magic"), "method"),
        (lambda: jaxbc.effective_specularity(0.5, 1.0, law="soft"), "law"),
        (lambda: jaxbc.effective_specularity(0.5, 1.0, kinematics="curved"), "kinematics"),
        (
            lambda: jaxbc.effective_specularity(0.5, 1.0, kinematics="full", method="series"),
            "Available",
        ),
    ],
)
def test_bad_input_raises_value_error(call, name):
    with pytest.raises(ValueError, match=name):
        call()


def test_traced_out_of_domain_gives_nan():
    f = jax.jit(lambda u, t, mu, e: jaxbc.specularity(u, t, mu=mu, e_w=e))
    good = (0.5, 0.1, 0.3, 0.9)
    assert bool(jnp.isfinite(f(*good)))
    for i, bad in [(1, -0.1), (2, -0.3), (3, 1.5), (3, -0.5)]:
        args = list(good)
        args[i] = bad
        assert bool(jnp.isnan(f(*args))), (i, bad)
    g = jax.jit(jaxbc.effective_specularity)
    assert bool(jnp.isnan(g(0.5, -2.0)))
    out = jax.vmap(jaxbc.effective_specularity)(jnp.array([0.5, 0.5]), jnp.array([1.0, -1.0]))
    assert bool(jnp.isfinite(out[0])) and bool(jnp.isnan(out[1]))


def test_law_by_name_uses_that_law():
    """law="wu" means Wu et al. (checked against mpmath in test_quadrature), not rigid."""
    r = jnp.array([0.0, 0.5, 2.0])
    by_name = jaxbc.effective_specularity(r, 2.0, law="wu")
    by_instance = jaxbc.effective_specularity(r, law=jaxbc.WuEtAl(2.0 / 3.5 / 1.9, 0.9))
    np.testing.assert_allclose(by_name, by_instance, rtol=1e-14)
    rigid = jaxbc.effective_specularity(r, 2.0, law="rigid")
    assert bool(jnp.all(jnp.abs(by_name / rigid - 1) > 1e-3))
    full = jaxbc.effective_specularity(0.0, 2.0, law="rigid", kinematics="full")
    c = 1 / math.sqrt(5.0)
    assert float(full) == pytest.approx(2 / 7 * ((1 - c) / 2 + 0.5 * (1 - 2 * c)), rel=1e-9)
