"""Hard cases of the solvers, second round (issue 23: items 5, 7, 8).

Each test checks against something independent of the solver: the closures' domain and the
limit of `d mu_s/d alpha` at `alpha = 0` derived on paper (and mpmath at 50 digits), the
global energy and momentum balances of a converged Couette flow, the plain call for
`jax.disable_jit()` (a different evaluation: op by op, no compiled program), and central
differences for a gradient.
"""

import dataclasses

import jax
import jax.numpy as jnp
import mpmath
import numpy as np
import pytest

from jaxbc import couette, riser

CLOSURES = (
    couette.solids_pressure,
    couette.shear_viscosity,
    couette.conductivity,
    couette.dissipation_rate,
)
BAGNOLD = couette.Material()
CS = couette.Material(radial="carnahan_starling")
WALL = couette.Wall(mu=0.3, e_w=0.9)
FLOW = couette.CouetteFlow(wall_speed=1.0, gap=0.02, alpha_mean=0.3)
N = 16  # one compiled Couette solve for every test here


# ---------------------------------------------------------------------------------------------
# 5. Closures outside their domain


@pytest.mark.parametrize("closure", CLOSURES, ids=lambda f: f.__name__)
@pytest.mark.parametrize(
    "material, alpha, theta, name",
    [
        (BAGNOLD, 0.3, -0.01, "theta"),
        (CS, 0.3, -0.01, "theta"),
        (CS, -0.1, 1.0, "alpha"),
        (CS, 1.0, 1.0, "alpha"),  # the pole of Carnahan-Starling's g0
        (CS, 1.5, 1.0, "alpha"),  # g0 < 0 beyond it
        (BAGNOLD, -0.1, 1.0, "alpha"),
        (BAGNOLD, 0.65, 1.0, "alpha"),
    ],
)
def test_closures_refuse_what_the_others_refuse(closure, material, alpha, theta, name):
    # the domain on paper: Theta >= 0, 0 <= alpha < alpha_max (Bagnold) or < 1 (CS)
    with pytest.raises(ValueError, match=name):
        closure(alpha, theta, material)
    traced = jax.jit(lambda a, t: closure(a, t, material))(alpha, theta)
    assert np.isnan(traced)  # under jit: NaN, never a plausible number


def test_closures_refuse_cs_radial_distribution_outside_0_1():
    for alpha in (-0.1, 1.0):
        with pytest.raises(ValueError, match="alpha"):
            couette.radial_distribution(alpha, CS)
    assert np.isnan(jax.jit(lambda a: couette.radial_distribution(a, CS))(1.0))
    # inside: the closed form (1 - a/2)/(1 - a)^3 at a = 0.5 is 6
    assert couette.radial_distribution(0.5, CS) == pytest.approx(6.0, rel=1e-15)


def _mu_s_mpmath(alpha, theta, m):
    """Lun et al. (1984) shear viscosity, MFiX form, Bagnold g0, in mpmath (module docstring)."""
    mpmath.mp.dps = 50
    a, th = mpmath.mpf(alpha), mpmath.mpf(theta)
    e, d_p, rho = mpmath.mpf(m.e), mpmath.mpf(m.d_p), mpmath.mpf(m.rho_p)
    eta = (1 + e) / 2
    g0 = 1 / (1 - mpmath.cbrt(a / mpmath.mpf(m.alpha_max)))
    mu_star = mpmath.mpf(5) / 96 * rho * d_p * mpmath.sqrt(mpmath.pi * th)
    mu_b = 256 / (5 * mpmath.pi) * mu_star * a**2 * g0
    kinetic = mu_star / (eta * (2 - eta) * g0) * (1 + mpmath.mpf(8) / 5 * eta * a * g0)
    kinetic *= 1 + mpmath.mpf(8) / 5 * eta * (3 * eta - 2) * a * g0
    return (2 + mpmath.mpf(m.lun_alpha)) / 3 * (kinetic + mpmath.mpf(3) / 5 * eta * mu_b)


def test_closures_viscosity_slope_at_alpha_0_is_minus_inf():
    # On paper: mu_s carries 1/g0 = 1 - (alpha/alpha_max)^(1/3), so for Theta > 0
    # d mu_s/d alpha = -((2 + a)/3) mu* / (3 eta (2 - eta) alpha_max^(1/3) alpha^(2/3)) + O(1):
    # -inf at alpha = 0, a genuine singularity (not a finite slope)
    m, theta = BAGNOLD, 1.0
    grad = jax.grad(lambda a: couette.shear_viscosity(a, theta, m))
    assert grad(0.0) == -np.inf
    eta = 0.5 * (1.0 + m.e)
    mu_star = 5.0 / 96.0 * m.rho_p * m.d_p * np.sqrt(np.pi * theta)
    lead = (2.0 + m.lun_alpha) / 3.0 * mu_star / (3.0 * eta * (2.0 - eta) * m.alpha_max ** (1 / 3))
    for alpha in (1e-12, 1e-9, 1e-6):
        with mpmath.workdps(50):  # a step relative to alpha: the singularity is at 0
            x = mpmath.mpf(alpha)
            ref = float(mpmath.diff(lambda a: _mu_s_mpmath(a, theta, m), x, h=x * 1e-20))
        assert float(grad(alpha)) == pytest.approx(ref, rel=1e-9)
        # the leading term dominates as alpha -> 0 (the O(1) rest relative to alpha^(2/3))
        assert ref * alpha ** (2 / 3) == pytest.approx(-lead, rel=10 * alpha ** (2 / 3))
    # Carnahan-Starling: finite (g0 is smooth at 0)
    assert np.isfinite(jax.grad(lambda a: couette.shear_viscosity(a, theta, CS))(0.0))


# ---------------------------------------------------------------------------------------------
# 8. Valid Couette inputs that used to fail from the default start


def _check_balances(sol, flow, material):
    assert bool(sol.converged), couette.RESULTS(int(sol.result))
    # x momentum: one uniform shear stress, the same on both walls (Eq. 30 at each)
    s_b, s_t = np.asarray(sol.wall_shear_stress)
    assert s_b > 0 and s_t == pytest.approx(s_b, rel=1e-10)
    # the mean volume fraction is the one asked for
    assert float(jnp.mean(sol.alpha)) == pytest.approx(float(flow.alpha_mean), rel=1e-10)
    # energy: work of the moving wall = bulk dissipation + wall dissipation
    budget = couette.energy_budget(sol, flow, material, WALL)
    rel = float(budget["imbalance"] / budget["wall_work"])
    assert abs(rel) < 1e-10
    assert float(budget["bulk_dissipation"]) > 0 and np.all(budget["wall_dissipation"] > 0)
    assert np.all(np.isfinite(sol.theta)) and np.all(sol.theta > 0)
    assert np.all(sol.alpha > 0) and np.all(sol.alpha < material.alpha_max)


def test_converges_gap_2dp():
    flow = dataclasses.replace(FLOW, gap=2.0 * BAGNOLD.d_p)  # d_p / gap = 1/2, the limit
    _check_balances(couette.solve_couette(flow, BAGNOLD, WALL, n_cells=N), flow, BAGNOLD)


def test_converges_alpha_mean_1e_3():
    flow = dataclasses.replace(FLOW, alpha_mean=1e-3)
    _check_balances(couette.solve_couette(flow, BAGNOLD, WALL, n_cells=N), flow, BAGNOLD)


def test_converges_e_1e_3_eager_and_jit():
    material = dataclasses.replace(BAGNOLD, e=1e-3)
    sol = couette.solve_couette(FLOW, material, WALL, n_cells=N)
    _check_balances(sol, FLOW, material)
    # the continuation is inside the compiled program: the same under jit
    jitted = jax.jit(lambda e: couette.solve_couette(
        FLOW, dataclasses.replace(BAGNOLD, e=e), WALL, n_cells=N))(1e-3)  # fmt: skip
    _check_balances(jitted, FLOW, material)
    np.testing.assert_allclose(jitted.theta, sol.theta, rtol=1e-8)


def test_converges_riser_failure_names_the_range():
    # beyond the documented range the failure is reported and names the range that converges
    mat = riser.Material(e=0.9, d_p=1.5e-4, rho_p=1500.0)
    gas = riser.Gas(rho=1.2, mu=1.8e-5)
    flow = riser.RiserFlow(radius=0.015, solids_flux=20.0, gas_flux=3.0)
    wall = riser.Wall(phi=0.1, e_w=0.9)
    with pytest.raises(riser.RiserConvergenceError, match="4 <= W_g <= 6"):
        riser.solve_riser(flow, gas, mat, wall, n_cells=16)


# ---------------------------------------------------------------------------------------------
# 7. disable_jit and the gradients of invalid members of a vmap


def test_disable_jit_same_answer():
    plain = couette.solve_couette(FLOW, BAGNOLD, WALL, n_cells=N)
    with jax.disable_jit():
        eager = couette.solve_couette(FLOW, BAGNOLD, WALL, n_cells=N)
    assert bool(eager.converged)
    np.testing.assert_allclose(eager.theta, plain.theta, rtol=1e-10)
    np.testing.assert_allclose(eager.slip, plain.slip, rtol=1e-10)
    _check_balances(eager, FLOW, BAGNOLD)


def test_vmap_invalid_member_gradient_nan():
    def slip(alpha_mean):
        flow = dataclasses.replace(FLOW, alpha_mean=alpha_mean)
        return couette.solve_couette(flow, BAGNOLD, WALL, n_cells=N, throw=False).slip[0]

    alphas = jnp.array([0.3, jnp.nan, 0.7])  # valid, NaN, above alpha_max (traced: invalid)
    values = jax.vmap(slip)(alphas)
    grads = jax.jit(jax.vmap(jax.grad(slip)))(alphas)
    assert np.isfinite(values[0]) and np.isnan(values[1]) and np.isnan(values[2])
    assert np.isnan(grads[1]) and np.isnan(grads[2])  # NaN like the value, never 0.0
    # the valid member's gradient: central differences of converged solves
    h = 1e-5
    fd = (slip(0.3 + h) - slip(0.3 - h)) / (2 * h)
    assert float(grads[0]) == pytest.approx(float(fd), rel=1e-6)
