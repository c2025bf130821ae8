"""Wall terms, laws and closures at the edges of their domains (issue 15, defects 8-11).

References are independent of the code: mpmath at 50 digits of the printed formulas, and
limits derived on paper (written out at each test).
"""

import math

import jax
import jax.numpy as jnp
import mpmath as mp
import numpy as np
import pytest

import jaxbc
from jaxbc import RigidBody, WuEtAl
from jaxbc._src.solvers import closures
from jaxbc.couette import Material

mp.mp.dps = 50
RHO, A_MAX, E_W = 2500.0, 0.65, 0.9
K_S = math.pi * math.sqrt(3.0) / 6.0  # Eq. 30's constant
K_D = math.pi * math.sqrt(3.0) / 4.0  # Eq. 29's constant
DTYPES = [np.float64, np.float32]
RTOL = {np.float64: 1e-14, np.float32: 2e-6}


def g0_mp(alpha, alpha_max):
    """Bagnold's g0 of the exact binary values, at 50 digits."""
    return 1 / (1 - mp.cbrt(mp.mpf(float(alpha)) / mp.mpf(float(alpha_max))))


# ---- defect 8: g0 one ulp below packing


@pytest.mark.parametrize("dtype", DTYPES)
@pytest.mark.parametrize("alpha_max", [0.65, 0.63, 0.5, 1.0, 0.1])
def test_bagnold_g0_negative_just_below_packing(dtype, alpha_max):
    # before: bagnold_g0(nextafter(0.65, 0), 0.65) = -4.5e15 (1 - cbrt(x) rounded to -2.2e-16)
    am = dtype(alpha_max)
    below = [np.nextafter(am, dtype(0))]
    for _ in range(40):
        below.append(np.nextafter(below[-1], dtype(0)))
    alphas = np.array(
        below + [am * dtype(f) for f in (0.999, 0.9, 0.5, 1e-3, 1e-20)] + [dtype(0)], dtype
    )
    g0 = np.asarray(jaxbc.bagnold_g0(alphas, am))
    assert g0.dtype == dtype
    ref = np.array([float(g0_mp(a, am)) for a in alphas])
    assert np.all(g0 >= 1.0) and np.all(np.isfinite(g0))
    np.testing.assert_allclose(g0, ref, rtol=RTOL[dtype])
    # the stress points along the slip, however close to packing
    s = jaxbc.collisional_wall_stress(
        dtype(0.4), dtype(0.01), alphas[0], rho_p=dtype(RHO), alpha_max=am, phi=dtype(0.2)
    )
    assert float(s) > 0 and np.isfinite(float(s))


def test_bagnold_g0_at_packing_refused_eagerly_nan_under_jit():
    with pytest.raises(ValueError, match=r"alpha / alpha_max must lie in \[0, 1\); got 1.0"):
        jaxbc.bagnold_g0(0.65, 0.65)
    with pytest.raises(ValueError, match=r"alpha / alpha_max"):
        jaxbc.bagnold_g0(np.array([0.1, 0.65]), 0.65)
    f = jax.jit(jaxbc.bagnold_g0)
    assert np.isnan(float(f(0.65, 0.65))) and np.isnan(float(f(0.7, 0.65)))
    s = jax.jit(
        lambda a: jaxbc.collisional_wall_stress(0.4, 0.01, a, rho_p=RHO, alpha_max=A_MAX, phi=0.2)
    )
    assert np.isnan(float(s(0.65)))


# ---- defect 9: derivatives at alpha = 0


def _wall_terms(dtype):
    d = dtype
    kw = dict(rho_p=d(RHO), alpha_max=d(A_MAX))
    return {
        "dissipation": lambda a: jaxbc.wall_dissipation(d(0.4), d(0.01), a, e_w=d(E_W), **kw),
        "stress_phi": lambda a: jaxbc.collisional_wall_stress(d(0.4), d(0.01), a, phi=d(0.2), **kw),
        "stress_mu": lambda a: jaxbc.collisional_wall_stress(
            d(0.4), d(0.01), a, mu=d(0.3), e_w=d(E_W), **kw
        ),
        "stress_spin": lambda a: jaxbc.collisional_wall_stress(
            d(0.0), d(0.01), a, mu=d(0.3), e_w=d(E_W), d_p=d(1e-3), dudn=d(50.0), **kw
        ),
        "energy_flux": lambda a: jaxbc.granular_energy_flux(
            d(0.4), d(0.01), a, mu=d(0.3), e_w=d(E_W), **kw
        ),
        "slip_residual": lambda a: jaxbc.slip_residual(
            d(0.4), d(0.01), a, traction=d(1.0), phi=d(0.2), **kw
        ),
        "energy_residual": lambda a: jaxbc.energy_flux_residual(
            d(0.4), d(0.01), a, conductive_flux_into_flow=d(1.0), phi=d(0.2), e_w=d(E_W), **kw
        ),
    }


@pytest.mark.parametrize("dtype", DTYPES)
@pytest.mark.parametrize("name", list(_wall_terms(np.float64)))
def test_nan_derivative_at_alpha_zero(name, dtype):
    # before: grad of wall_dissipation in alpha at 0 was NaN (0 * inf through the cube root)
    # On paper: every wall term is linear in alpha g0 / alpha_max = x (1 - x^(1/3))^-1 =
    # x + x^(4/3) + ..., so d/dalpha at 0 is (the term at contact = 1) / alpha_max: the slope
    # of the secant from 0 to a tiny alpha.
    f = _wall_terms(dtype)[name]
    zero = dtype(0)
    grads = [jax.grad(f)(zero), jax.jit(jax.grad(f))(zero)]
    grads.append(jax.vmap(jax.grad(f))(jnp.zeros(3, dtype))[0])
    tiny = dtype(1e-12) if dtype == np.float64 else dtype(1e-6)
    secant = (float(f(tiny)) - float(f(zero))) / float(tiny)
    for g in grads:
        assert np.isfinite(float(g))
        assert float(g) == pytest.approx(secant, rel=3e-4 if dtype == np.float64 else 3e-2)


def test_wall_dissipation_alpha_derivatives_against_mpmath():
    theta = 0.01

    def d_mp(a, am):
        x = a / am
        contact = x / (1 - mp.cbrt(x)) if x != 0 else mp.mpf(0)
        return K_D * RHO * contact * (1 - mp.mpf(E_W) ** 2) * mp.mpf(theta) ** 1.5

    f = lambda a, am: jaxbc.wall_dissipation(0.4, theta, a, rho_p=RHO, alpha_max=am, e_w=E_W)  # noqa: E731
    for a in (1e-9, 1e-3, 0.3, 0.6):
        da, dam = jax.grad(f, argnums=(0, 1))(a, A_MAX)
        ref_a = mp.diff(lambda t: d_mp(t, mp.mpf(A_MAX)), mp.mpf(a))
        ref_am = mp.diff(lambda t, a=a: d_mp(mp.mpf(a), t), mp.mpf(A_MAX))
        assert float(da) == pytest.approx(float(ref_a), rel=1e-12)
        assert float(dam) == pytest.approx(float(ref_am), rel=1e-11)
    # at alpha = 0, on paper: dD/dalpha = K_D rho (1 - e_w^2) Theta^1.5 / alpha_max and
    # dD/dalpha_max = 0
    da, dam = jax.grad(f, argnums=(0, 1))(0.0, A_MAX)
    assert float(da) == pytest.approx(K_D * RHO * (1 - E_W**2) * theta**1.5 / A_MAX, rel=1e-14)
    assert float(dam) == 0.0


def test_bagnold_g0_derivative_at_zero_is_documented_inf():
    # dg0/dalpha = g0^2 / (3 alpha_max x^(2/3)) -> +inf at 0 (the true one-sided derivative);
    # dg0/dalpha_max = 0 there (g0 = 1 for every alpha_max)
    assert float(jax.grad(jaxbc.bagnold_g0)(0.0, A_MAX)) == np.inf
    assert float(jax.grad(jaxbc.bagnold_g0, argnums=1)(0.0, A_MAX)) == 0.0
    a = 0.2
    ref = mp.diff(lambda t: 1 / (1 - mp.cbrt(t / mp.mpf(A_MAX))), mp.mpf(a))
    assert float(jax.grad(jaxbc.bagnold_g0)(a, A_MAX)) == pytest.approx(float(ref), rel=1e-13)


@pytest.mark.parametrize("radial", ["bagnold", "carnahan_starling"])
@pytest.mark.parametrize("dtype", DTYPES)
def test_closures_derivatives_at_alpha_zero(radial, dtype):
    d = dtype
    mat = Material(e=d(0.9), d_p=d(1e-3), rho_p=d(RHO), alpha_max=d(A_MAX), radial=radial)
    theta = d(0.01)
    eta = 0.95
    # on paper, at alpha = 0 (g0 = 1, d(alpha g0)/dalpha = 1): dP/dalpha = rho Theta,
    # dgamma/dalpha = 0
    dp = jax.grad(lambda a: closures.solids_pressure(a, theta, mat))(d(0))
    assert float(dp) == pytest.approx(RHO * 0.01, rel=RTOL[dtype])
    dg = jax.grad(lambda a: closures.dissipation_rate(a, theta, mat))(d(0))
    assert float(dg) == 0.0
    for fn in (closures.shear_viscosity, closures.conductivity):
        g = float(jax.grad(lambda a, fn=fn: fn(a, theta, mat))(d(0)))
        if radial == "bagnold":
            # they carry 1/g0 = 1 - x^(1/3): d/dalpha = -inf at 0 (documented)
            assert g == -np.inf
        else:
            assert np.isfinite(g)
        # and finite just above 0, in both dtypes
        assert np.isfinite(float(jax.grad(lambda a, fn=fn: fn(a, theta, mat))(d(1e-4))))
    # Carnahan-Starling mu_s slope at 0 on paper: with g0 = 1 + 5/2 alpha + ..., 1/g0 =
    # 1 - 5/2 alpha, mu_s = c mu* [1/g0 (1 + 1.6 eta ag)(1 + 1.6 eta (3 eta - 2) ag)/(eta(2-eta))
    # + 0.6 eta mu_b/mu*], mu_b ~ alpha^2: slope c mu* [-5/2 + 1.6 eta (3 eta - 1)]/(eta (2-eta))
    if radial == "carnahan_starling":
        mu_star = 5 / 96 * RHO * 1e-3 * math.sqrt(math.pi * 0.01)
        slope = 3.6 / 3 * mu_star * (-2.5 + 1.6 * eta * (3 * eta - 1)) / (eta * (2 - eta))
        g = jax.grad(lambda a: closures.shear_viscosity(a, theta, mat))(d(0))
        assert float(g) == pytest.approx(slope, rel=RTOL[dtype] * 10)


def test_closures_match_printed_formulas():
    # the closures rewritten in alpha g0 and 1/g0: same values as the module's formulas
    mat = Material()
    a, th = 0.3, 0.02
    g0 = float(g0_mp(a, mat.alpha_max))
    eta = 0.5 * (1 + mat.e)
    p = mat.rho_p * a * th * (1 + 4 * eta * a * g0)
    mu_star = 5 / 96 * mat.rho_p * mat.d_p * math.sqrt(math.pi * th)
    mu_b = 256 / (5 * math.pi) * mu_star * a**2 * g0
    kin = mu_star / (eta * (2 - eta) * g0) * (1 + 1.6 * eta * a * g0)
    kin *= 1 + 1.6 * eta * (3 * eta - 2) * a * g0
    mu_s = (2 + mat.lun_alpha) / 3 * (kin + 0.6 * eta * mu_b)
    gamma = 12 * (1 - mat.e**2) * mat.rho_p * a**2 * g0 * th**1.5 / (math.sqrt(math.pi) * mat.d_p)
    assert float(closures.solids_pressure(a, th, mat)) == pytest.approx(p, rel=1e-14)
    assert float(closures.shear_viscosity(a, th, mat)) == pytest.approx(mu_s, rel=1e-14)
    assert float(closures.dissipation_rate(a, th, mat)) == pytest.approx(gamma, rel=1e-14)


# ---- Theta = 0, slip 0 with spin, every wall friction


WALLS = [
    dict(mu=0.3, e_w=0.9),
    dict(mu=0.0, e_w=0.9),
    dict(mu=1e30, e_w=1.0),
    dict(mu=0.3, e_w=0.0),
    dict(mu=0.3, e_w=1.0),
    dict(mu=0.3, e_w=0.9, d_p=1e-3, dudn=50.0),
    dict(law=WuEtAl(0.3, 0.9)),
]


@pytest.mark.parametrize("wall", WALLS, ids=lambda w: ",".join(f"{k}={v}" for k, v in w.items()))
def test_wall_stress_cold_wall_theta_zero(wall):
    # On paper: as Theta -> 0, r -> inf, every collision slides and r phi' -> mu (1 + e_w)/
    # sqrt(6 pi) (S/N -> mu, Eq. 47), so S = K_S rho c sqrt(Theta) phi' u = K_S rho c sqrt(3)
    # Theta r phi' -> 0 with slope K_S rho c mu (1 + e_w) sign(u) / sqrt(2 pi) (c the contact).
    alpha, u = 0.3, 0.4
    c = alpha / A_MAX / (1 - (alpha / A_MAX) ** (1 / 3))
    law = wall.get("law")
    mu, e_w = (float(law.mu), float(law.e_w)) if law is not None else (wall["mu"], wall["e_w"])

    def s(t, v=u):
        return jaxbc.collisional_wall_stress(v, t, alpha, rho_p=RHO, alpha_max=A_MAX, **wall)

    assert float(s(0.0)) == 0.0
    slope = K_S * RHO * c * mu * (1 + e_w) / math.sqrt(2 * math.pi)
    for g in (jax.grad(s)(0.0), jax.jit(jax.grad(s))(0.0)):
        assert float(g) == pytest.approx(slope, rel=1e-12)
    if 0 < mu < 1e3:  # the one-sided secant agrees (Theta small enough to slide throughout)
        assert float(s(1e-12)) / 1e-12 == pytest.approx(slope, rel=1e-6)
    # d/du and d/dmu at Theta = 0: S(Theta = 0) = 0 for every u and mu
    assert float(jax.grad(s, argnums=1)(0.0, u)) == 0.0
    assert float(jax.grad(s, argnums=1)(0.0, 0.0)) == 0.0
    # the energy flux u S - D: slope u dS/dTheta - 0 (D ~ Theta^1.5)
    kw = {k: v for k, v in wall.items() if k != "e_w"}
    if law is None:
        kw["e_w"] = e_w
    q = jax.grad(
        lambda t: jaxbc.granular_energy_flux(u, t, alpha, rho_p=RHO, alpha_max=A_MAX, **kw)
    )(0.0)
    assert float(q) == pytest.approx(u * slope, rel=1e-12)


@pytest.mark.parametrize("method", ["exact", "quadrature", "surrogate", "fit"])
def test_wall_stress_theta_slope_halved_at_huge_slip(method):
    # before: dS/dTheta at u_slip = 1e300 was half the true one (d phi'/dr ~ 1/r^2 underflows),
    # and u_slip = inf gave NaN. On paper (all collisions slide, as at Theta = 0): S =
    # K_S rho c mu (1 + e_w) sign(u) Theta / sqrt(2 pi), linear in Theta, independent of u.
    alpha, theta, mu = 0.3, 0.01, 0.3
    c = alpha / A_MAX / (1 - (alpha / A_MAX) ** (1 / 3))
    slope = K_S * RHO * c * mu * (1 + E_W) / math.sqrt(2 * math.pi)

    def s(u, t):
        return jaxbc.collisional_wall_stress(
            u, t, alpha, rho_p=RHO, alpha_max=A_MAX, mu=mu, e_w=E_W, method=method
        )

    for u in (1e300, np.inf, -np.inf, -1e200):
        assert float(s(u, theta)) == pytest.approx(np.sign(u) * slope * theta, rel=1e-14)
        du, dt = jax.grad(s, argnums=(0, 1))(u, theta)
        assert float(du) == pytest.approx(0.0, abs=1e-290)
        assert float(dt) == pytest.approx(np.sign(u) * slope, rel=1e-14)
    # continuous across the switch to the limit at |r| = 1e12; the surrogate's own asymptote
    # is 1.47e-8 off the exact limit (measured; inside its stated 3.3e-3)
    u0 = 1e12 * math.sqrt(3 * theta)
    lo, hi = float(s(u0 * (1 - 1e-9), theta)), float(s(u0 * (1 + 1e-9), theta))
    assert hi == pytest.approx(lo, rel=2e-8 if method == "surrogate" else 1e-14)


@pytest.mark.parametrize("wall", WALLS, ids=lambda w: ",".join(f"{k}={v}" for k, v in w.items()))
@pytest.mark.parametrize("theta", [0.0, 1e-300, 1e-8, 0.01, 1e10])
@pytest.mark.parametrize("u", [0.0, 0.4, -3.0])
def test_wall_terms_finite_with_finite_gradients_at_the_edges(wall, theta, u):
    alpha = 0.3

    def s(v, t, a):
        return jaxbc.collisional_wall_stress(v, t, a, rho_p=RHO, alpha_max=A_MAX, **wall)

    val = s(u, theta, alpha)
    assert np.isfinite(float(val))
    if "d_p" not in wall:  # without spin the stress points along the slip (or vanishes)
        assert float(val) * u >= 0.0 and (u != 0.0 or float(val) == 0.0)
    grads = jax.grad(s, argnums=(0, 1, 2))(u, theta, alpha)
    assert all(np.isfinite(float(g)) for g in grads), grads
    if "mu" in wall and wall["mu"] < 1e3:
        dmu = jax.grad(
            lambda m: jaxbc.collisional_wall_stress(
                u, theta, alpha, rho_p=RHO, alpha_max=A_MAX, **{**wall, "mu": m}
            )
        )(wall["mu"])
        assert np.isfinite(float(dmu))


def test_wall_terms_float32_edges_follow_dtype():
    d = np.float32
    f = lambda t, a: jaxbc.collisional_wall_stress(  # noqa: E731
        d(0.4), t, a, rho_p=d(RHO), alpha_max=d(A_MAX), mu=d(0.3), e_w=d(E_W)
    )
    for t, a in [
        (d(0), d(0)),
        (d(0), d(0.3)),
        (d(1e-30), d(0)),
        (d(0.01), np.nextafter(d(0.65), d(0))),
    ]:
        v = f(t, a)
        assert v.dtype == np.float32 and np.isfinite(float(v))
        ga, gt = jax.grad(f, argnums=(1, 0))(t, a)
        assert ga.dtype == np.float32 and np.isfinite(float(ga)) and np.isfinite(float(gt))


@pytest.mark.parametrize(
    "call",
    [
        lambda x: jaxbc.wall_dissipation(0.4, x, 0.3, rho_p=RHO, alpha_max=A_MAX, e_w=E_W),
        lambda x: jaxbc.wall_dissipation(0.4, 0.01, x, rho_p=RHO, alpha_max=A_MAX, e_w=E_W),
        lambda x: jaxbc.collisional_wall_stress(
            x, 0.01, 0.3, rho_p=RHO, alpha_max=A_MAX, mu=0.3, e_w=E_W
        ),
        lambda x: jaxbc.collisional_wall_stress(
            0.4, x, 0.3, rho_p=RHO, alpha_max=A_MAX, mu=0.3, e_w=E_W
        ),
        lambda x: jaxbc.collisional_wall_stress(
            0.4, 0.01, 0.3, rho_p=RHO, alpha_max=A_MAX, mu=x, e_w=E_W
        ),
        lambda x: jaxbc.collisional_wall_stress(0.4, 0.01, 0.3, rho_p=x, alpha_max=A_MAX, phi=0.2),
        lambda x: jaxbc.bagnold_g0(0.3, x),
        lambda x: jaxbc.slip_residual(
            0.4,
            0.01,
            0.3,
            traction=1.0,
            rho_p=RHO,
            alpha_max=A_MAX,
            phi=0.2,
            tan_delta=x,
            frictional_normal_stress=1.0,
        ),
        lambda x: jaxbc.stress_ratio(x, 0.1, E_W),
        lambda x: jaxbc.jenkins_sliding_ratio(x),
        lambda x: jaxbc.jenkins_no_sliding_ratio(0.1, x),
        lambda x: closures.shear_viscosity(x, 0.01, Material()),
        lambda x: closures.conductivity(0.3, x, Material()),
        lambda x: RigidBody(0.3, E_W).tangential_impulse(1.0, x),
    ],
)
def test_nan_input_gives_nan_never_a_number(call):
    for f in (call, jax.jit(call)):
        assert np.all(np.isnan(np.asarray(f(float("nan")))))


# ---- defect 10: complex input


C = jnp.asarray(0.5 + 0.0j)


@pytest.mark.parametrize(
    "call,name",
    [
        (lambda: jaxbc.effective_specularity(C, 1.0), "r"),
        (lambda: jaxbc.effective_specularity(0.5, C), "k"),
        (lambda: jaxbc.effective_specularity(np.array([0.5 + 0j]), 1.0), "r"),
        (lambda: jaxbc.effective_specularity(np.complex128(0.5), 1.0), "r"),
        (lambda: jaxbc.specularity(C, 0.01, mu=0.3, e_w=E_W), "u_slip"),
        (lambda: jaxbc.specularity(0.5, C, mu=0.3, e_w=E_W), "theta"),
        (lambda: jaxbc.specularity(0.5, 0.01, mu=C, e_w=E_W), "mu"),
        (lambda: jaxbc.specularity(0.5, 0.01, mu=0.3, e_w=E_W, d_p=1e-3, dudn=C), "dudn"),
        (lambda: jaxbc.normalised_slip(C, 0.01), "u_slip"),
        (lambda: RigidBody(C, E_W), "mu"),
        (lambda: RigidBody(0.3, np.array(0.9 + 0j)), "e_w"),
        (lambda: WuEtAl(0.3, E_W, nu=C), "nu"),
        (
            lambda: jaxbc.collisional_wall_stress(
                C, 0.01, 0.3, rho_p=RHO, alpha_max=A_MAX, phi=0.2
            ),
            "u_slip",
        ),
        (
            lambda: jaxbc.wall_dissipation(0.4, 0.01, C, rho_p=RHO, alpha_max=A_MAX, e_w=E_W),
            "alpha",
        ),
        (lambda: jaxbc.bagnold_g0(0.3, C), "alpha_max"),
        (lambda: jaxbc.stress_ratio(C, 0.1, E_W), "r"),
        (lambda: closures.solids_pressure(C, 0.01, Material()), "alpha"),
        (lambda: closures.conductivity(0.3, C, Material()), "theta"),
        (lambda: RigidBody(0.3, E_W).rebound(1.0, C), "c_t"),
        (lambda: jaxbc.fit.target_phi_prime(C, 1.0), "r"),
        (lambda: jaxbc.fit.max_relative_error(C, 1.0), "approx"),
        (lambda: jaxbc.k_parameter(0.3, C), "e_w"),
    ],
)
def test_complex_arrays_are_accepted_silently(call, name):
    # before: complex jax arrays gave a (real-looking) value, e.g. phi'(0.5+0j, 1) = 0.0293
    with pytest.raises(ValueError, match=rf"^{name} must be a real number.*complex"):
        call()


def test_complex_traced_input_refused_under_jit():
    f = jax.jit(lambda r: jaxbc.effective_specularity(r, 1.0))
    with pytest.raises(ValueError, match=r"^r must be a real number.*complex"):
        f(C)


# ---- defect 11: errors that name the parameter


@pytest.mark.parametrize(
    "call,match",
    [
        (lambda: jaxbc.effective_specularity(None, 0.5), r"^r must be a real number.*None"),
        (lambda: jaxbc.effective_specularity(object(), 0.5), r"^r must be a real number.*object"),
        (lambda: jaxbc.effective_specularity(0.5, object()), r"^k must be a real number"),
        (
            lambda: jaxbc.effective_specularity([[0.1], [0.1, 0.2]], 0.5),
            r"^r must be a real number",
        ),
        (lambda: jaxbc.specularity(None, 0.01, mu=0.3, e_w=E_W), r"^u_slip must be a real number"),
        (lambda: jaxbc.specularity(0.5, None, mu=0.3, e_w=E_W), r"^theta must be a real number"),
        (lambda: jaxbc.normalised_slip(0.5, object()), r"^theta must be a real number"),
        (
            lambda: jaxbc.wall_dissipation(0.4, None, 0.3, rho_p=RHO, alpha_max=A_MAX, e_w=E_W),
            r"^theta must be a real number",
        ),
        (
            lambda: jaxbc.wall_dissipation(0.4, 0.01, None, rho_p=RHO, alpha_max=A_MAX, e_w=E_W),
            r"^alpha must be a real number",
        ),
        (
            lambda: jaxbc.wall_dissipation(0.4, 0.01, 0.3, rho_p=None, alpha_max=A_MAX, e_w=E_W),
            r"^rho_p must be a real number",
        ),
        (
            lambda: jaxbc.collisional_wall_stress(
                None, 0.01, 0.3, rho_p=RHO, alpha_max=A_MAX, phi=0.2
            ),
            r"^u_slip must be a real number",
        ),
        (lambda: jaxbc.bagnold_g0(0.3, None), r"^alpha_max must be a real number"),
        (lambda: jaxbc.normalised_stress_ratio(1.0, 0.1, None), r"^e_w must be a real number"),
        (lambda: jaxbc.jenkins_sliding_ratio(None), r"^mu must be a real number"),
        (
            lambda: jaxbc.slip_residual(
                0.4, 0.01, 0.3, traction=None, rho_p=RHO, alpha_max=A_MAX, phi=0.2
            ),
            r"^traction must be a real number",
        ),
        (lambda: closures.solids_pressure(None, 0.01, Material()), r"^alpha must be a real number"),
        (lambda: RigidBody(0.3, E_W).tangential_impulse(None, 1.0), r"^c_n must be a real number"),
        (lambda: jaxbc.fit.target_phi_prime(None, 1.0), r"^r must be a real number"),
        (lambda: jaxbc.k_parameter(None, 0.9), r"^mu must be a real number"),
    ],
)
def test_errors_that_do_not_name_the_parameter(call, match):
    # before: "None is not a valid value for jnp.array", "Cannot determine dtype of <object>"
    with pytest.raises(ValueError, match=match):
        call()


def test_law_with_none_accepted_and_failing_on_use():
    # before: RigidBody(None, 0.9) was accepted (JAX rebuilt pytrees through __init__ with None
    # and sentinel leaves, so the constructor had to let them through) and failed on use.
    # Issue 15 defect 11, issue 16: refused at construction, naming the field; JAX's rebuilding
    # goes around the constructor, so tree_map to None still works.
    for make, field in [
        (lambda: RigidBody(None, 0.9), "mu"),
        (lambda: RigidBody(0.3, None), "e_w"),
        (lambda: WuEtAl(None, 0.9), "mu"),
        (lambda: WuEtAl(0.3, 0.9, nu=None), "nu"),
        (lambda: RigidBody(object(), 0.9), "mu"),
        (lambda: WuEtAl(0.3, jax.ShapeDtypeStruct((), jnp.float64)), "e_w"),
    ]:
        with pytest.raises(ValueError, match=rf"^{field} must be a real number"):
            make()
    blank = jax.tree_util.tree_map(lambda x: None, WuEtAl(0.3, 0.9))
    assert blank.mu is None and blank.e_w is None and blank.nu is None
    sentinel = object()
    odd = jax.tree_util.tree_map(lambda x: sentinel, RigidBody(0.3, 0.9))
    assert odd.mu is sentinel and odd.e_w is sentinel
    # a rebuilt law keeps the constructor's (checked, converted) leaves unchanged
    law = WuEtAl(0.3, 0.9, nu=0.25)
    back = jax.tree_util.tree_map(lambda x: x, law)
    assert type(back) is WuEtAl and (back.mu, back.e_w, back.nu) == (law.mu, law.e_w, law.nu)
    np.testing.assert_allclose(float(back.psi_crit), float(law.psi_crit), rtol=0)


def test_lists_work_as_numpy_arrays():
    r = [0.0, 0.5, 2.0]
    np.testing.assert_array_equal(
        jaxbc.effective_specularity(r, 1.0), jaxbc.effective_specularity(np.array(r), 1.0)
    )
    np.testing.assert_array_equal(
        jaxbc.effective_specularity(0.5, [0.5, 1.0]),
        jaxbc.effective_specularity(0.5, np.array([0.5, 1.0])),
    )
    u = [0.1, 0.2]
    kw = dict(rho_p=RHO, alpha_max=A_MAX, mu=0.3, e_w=E_W)
    np.testing.assert_array_equal(
        jaxbc.collisional_wall_stress(u, [0.01, 0.02], [0.2, 0.3], **kw),
        jaxbc.collisional_wall_stress(
            np.array(u), np.array([0.01, 0.02]), np.array([0.2, 0.3]), **kw
        ),
    )
    np.testing.assert_array_equal(
        jaxbc.wall_dissipation(0.4, [0.01], [0.3], rho_p=RHO, alpha_max=A_MAX, e_w=[0.5, 0.9]),
        jaxbc.wall_dissipation(
            0.4,
            np.array([0.01]),
            np.array([0.3]),
            rho_p=RHO,
            alpha_max=A_MAX,
            e_w=np.array([0.5, 0.9]),
        ),
    )
    np.testing.assert_array_equal(
        jaxbc.bagnold_g0([0.0, 0.3], 0.65), jaxbc.bagnold_g0(np.array([0.0, 0.3]), 0.65)
    )
    np.testing.assert_array_equal(
        closures.solids_pressure([0.1, 0.3], 0.01, Material()),
        closures.solids_pressure(np.array([0.1, 0.3]), 0.01, Material()),
    )
    np.testing.assert_array_equal(
        RigidBody(0.3, E_W).tangential_impulse([1.0, 2.0], [0.1, 3.0]),
        RigidBody(0.3, E_W).tangential_impulse(np.array([1.0, 2.0]), np.array([0.1, 3.0])),
    )


@pytest.mark.parametrize(
    "call,first,second",
    [
        (lambda: jaxbc.effective_specularity(jnp.ones(3), jnp.ones(2)), "r", "k"),
        (
            lambda: jaxbc.collisional_wall_stress(
                jnp.ones(3), jnp.ones(2), 0.3, rho_p=RHO, alpha_max=A_MAX, phi=0.2
            ),
            "u_slip",
            "theta",
        ),
        (
            lambda: jaxbc.specularity(jnp.ones(3), 0.01, mu=jnp.ones(4), e_w=E_W),
            "u_slip",
            "mu",
        ),
        (
            lambda: jaxbc.wall_dissipation(
                0.4, 0.01, jnp.full(3, 0.3), rho_p=RHO, alpha_max=A_MAX, e_w=[0.5, 0.9]
            ),
            "alpha",
            "e_w",
        ),
        (lambda: jaxbc.bagnold_g0(jnp.zeros(2), jnp.full(3, 0.6)), "alpha", "alpha_max"),
        (lambda: jaxbc.stress_ratio(jnp.ones(2), jnp.ones(3), E_W), "r", "phi_prime"),
        (lambda: closures.conductivity(jnp.zeros(2), jnp.ones(3), Material()), "alpha", "theta"),
        (lambda: RigidBody(0.3, E_W).rebound(jnp.ones(2), jnp.ones(3)), "c_n", "c_t"),
        (lambda: jaxbc.fit.target_phi_prime(jnp.ones(2), jnp.ones(3)), "r", "k"),
    ],
)
def test_mismatched_shapes_name_both_parameters(call, first, second):
    # before: JAX's "Incompatible shapes for broadcasting: shapes=[(3,), (2,)]", no names
    with pytest.raises(
        ValueError, match=rf"^{first} \(shape \(\d,\)\) and {second} \(shape \(\d,\)\) do not"
    ):
        call()


@pytest.mark.parametrize("radial", ["bagnold", "carnahan_starling"])
def test_contact_factor_nan_derivative_at_alpha_zero(radial):
    # the solvers' wall contact alpha g0 / alpha_max: on paper g0(0) = 1 for both, so the
    # slope at 0 is 1/alpha_max (alpha * g0(alpha) through autodiff gave NaN with Bagnold)
    mat = Material(radial=radial)
    g = jax.grad(closures.contact_factor)(0.0, mat)
    assert float(g) == pytest.approx(1 / mat.alpha_max, rel=1e-14)
    a = 0.3
    g0 = float(g0_mp(a, mat.alpha_max)) if radial == "bagnold" else (1 - a / 2) / (1 - a) ** 3
    assert float(closures.contact_factor(a, mat)) == pytest.approx(a * g0 / 0.65, rel=1e-14)
