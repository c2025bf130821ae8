"""The solvers' one-pass closures (`lun_closures`, `bagnold_terms`) against mpmath.

The reference writes Lun et al. (1984) in MFiX's form (the module docstring of
`jaxbc._src.solvers.closures`) from scratch at 40 digits, `g0` straight from its definition
(`1/(1 - (alpha/alpha_max)^(1/3))`, Carnahan–Starling `(1 - alpha/2)/(1 - alpha)^3`), and
differentiates it by mpmath; nothing of the code under test is used.
"""

import math

import jax
import jax.numpy as jnp
import mpmath as mp
import numpy as np
import pytest

from jaxbc._src.boundary import bagnold_terms
from jaxbc._src.solvers.closures import Material, lun_closures

DPS = 40


def _reference(alpha, theta, e, d_p, rho_p, alpha_max, lun_alpha, radial):
    """`(P, mu_s, kappa, gamma, alpha g0/alpha_max)` at 40 digits (mpmath numbers in, out)."""
    if radial == "bagnold":
        g0 = 1 / (1 - mp.cbrt(alpha / alpha_max))
    else:
        g0 = (1 - alpha / 2) / (1 - alpha) ** 3
    eta = (1 + e) / 2
    pressure = rho_p * alpha * theta * (1 + 4 * eta * alpha * g0)
    mu_star = mp.mpf(5) / 96 * rho_p * d_p * mp.sqrt(mp.pi * theta)
    mu_b = 256 / (5 * mp.pi) * mu_star * alpha**2 * g0
    mu_s = (2 + lun_alpha) / 3 * (
        mu_star / (eta * (2 - eta) * g0)
        * (1 + mp.mpf(8) / 5 * eta * alpha * g0)
        * (1 + mp.mpf(8) / 5 * eta * (3 * eta - 2) * alpha * g0)
        + mp.mpf(3) / 5 * eta * mu_b
    )  # fmt: skip
    k_star = 75 * rho_p * d_p * mp.sqrt(mp.pi * theta) / (48 * eta * (41 - 33 * eta))
    twelve_fifths = mp.mpf(12) / 5
    kappa = k_star * (
        (1 / g0 + twelve_fifths * eta * alpha)
        * (1 + twelve_fifths * eta**2 * (4 * eta - 3) * alpha * g0)
        + 64 / (25 * mp.pi) * (41 - 33 * eta) * (eta * alpha) ** 2 * g0
    )  # fmt: skip
    gamma = 12 * (1 - e**2) * rho_p * alpha**2 * g0 * theta ** mp.mpf(1.5) / (mp.sqrt(mp.pi) * d_p)
    return pressure, mu_s, kappa, gamma, alpha * g0 / alpha_max


MAT = dict(e=0.9, d_p=1e-3, rho_p=2500.0, alpha_max=0.65, lun_alpha=1.6)
# dilute, moderate, dense, one part in 1e12 below packing (Bagnold's g0 ~ 2e12 there)
ALPHAS = [1e-9, 0.05, 0.3, 0.6, 0.65 * (1 - 1e-12)]


@pytest.mark.parametrize("radial", ["bagnold", "carnahan_starling"])
@pytest.mark.parametrize("alpha", ALPHAS)
def test_lun_closures_match_mpmath(radial, alpha):
    theta = 0.37
    mat = Material(**MAT, radial=radial)
    got = lun_closures(jnp.float64(alpha), jnp.float64(theta), mat)
    with mp.workdps(DPS):
        want = _reference(mp.mpf(alpha), mp.mpf(theta), *map(mp.mpf, MAT.values()), radial)
    for name, g, w in zip(got._fields, got, want, strict=True):
        # the same float64 alpha in both: near packing too (the gap alpha_max - alpha exact)
        np.testing.assert_allclose(float(g), float(w), rtol=1e-13, err_msg=name)


@pytest.mark.parametrize("alpha", [0.05, 0.3, 0.6])
def test_lun_closures_derivatives_match_mpmath(alpha):
    """d/dalpha, d/dTheta, d/de and d/dalpha_max of every closure (Bagnold) against mpmath."""
    theta = 0.37

    def f(a, th, e, amax):
        m = Material(e=e, d_p=1e-3, rho_p=2500.0, alpha_max=amax, lun_alpha=1.6)
        return jnp.stack(list(lun_closures(a, th, m)))

    args = (alpha, theta, 0.9, 0.65)
    jac = np.stack(jax.jacfwd(f, argnums=(0, 1, 2, 3))(*map(jnp.float64, args)), axis=1)
    jac_rev = np.stack(jax.jacrev(f, argnums=(0, 1, 2, 3))(*map(jnp.float64, args)), axis=1)
    with mp.workdps(DPS):

        def ref(i, j):
            def one(v):
                a = [mp.mpf(x) for x in args]
                a[j] = v
                return _reference(a[0], a[1], a[2], mp.mpf("1e-3"), mp.mpf(2500), a[3],
                                  mp.mpf("1.6"), "bagnold")[i]  # fmt: skip

            return float(mp.diff(one, mp.mpf(args[j])))

        want = np.array([[ref(i, j) for j in range(4)] for i in range(5)])
    np.testing.assert_allclose(jac, want, rtol=1e-11, atol=0)
    np.testing.assert_allclose(jac_rev, want, rtol=1e-11, atol=0)


def test_bagnold_terms_at_alpha_zero():
    """At `alpha = 0`: `alpha g0/alpha_max = 0` with slope `1/alpha_max`; `1/g0 = 1` with
    slope `-inf` (`1 - (alpha/alpha_max)^(1/3)`), and `d(1/g0)/dalpha_max = 0` there."""
    amax = 0.65
    (c, inv), (dc, dinv) = jax.jvp(bagnold_terms, (0.0, amax), (1.0, 0.0))
    assert float(c) == 0.0 and float(inv) == 1.0
    assert float(dc) == pytest.approx(1 / amax, rel=1e-15)
    assert float(dinv) == -math.inf
    # alpha held constant (its tangent a symbolic zero, as jax.grad/jacfwd in alpha_max give)
    _, (dc_m, dinv_m) = jax.jvp(lambda m: bagnold_terms(0.0, m), (amax,), (1.0,))
    assert float(dc_m) == 0.0 and float(dinv_m) == 0.0


def test_lun_closures_nan_at_packing_and_float32():
    """`alpha >= alpha_max` gives NaN (never a finite value); float32 in, float32 out."""
    mat = Material()
    out = lun_closures(jnp.array([0.65, 0.7]), 0.5, mat)
    assert all(np.isnan(np.asarray(v)).all() for v in out)
    out32 = lun_closures(jnp.float32(0.3), jnp.float32(0.5), Material(e=np.float32(0.9)))
    assert all(v.dtype == jnp.float32 for v in out32)
    with mp.workdps(DPS):
        want = _reference(mp.mpf(0.3), mp.mpf(0.5), *map(mp.mpf, MAT.values()), "bagnold")
    np.testing.assert_allclose(np.array(out32, np.float64), np.array(want, float), rtol=3e-6)
