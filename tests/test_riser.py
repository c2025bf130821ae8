"""Fully developed gas–solid riser flow (Sinclair & Jackson 1989): independent checks.

Integral balances recomputed from the returned profiles with the public closures and the core
wall terms, the two modes against each other, grid convergence on three grids, implicit
gradients against central finite differences, bad input and result codes.
"""

import jax
import jax.numpy as jnp
import numpy as np
import pytest

import jaxbc
from jaxbc.couette import radial_distribution, solids_pressure
from jaxbc.riser import (
    RESULTS,
    Gas,
    Material,
    RiserConvergenceError,
    RiserFlow,
    Wall,
    drag_coefficient,
    riser_budgets,
    solve_riser,
)

MAT = Material(e=0.9, d_p=1.5e-4, rho_p=1500.0)
GAS = Gas(rho=1.2, mu=1.8e-5)
FLOW = RiserFlow(radius=0.015, solids_flux=20.0, gas_flux=6.0)  # U_g = 5 m/s
WALL = Wall(phi=0.1, e_w=0.9)
N = 32


@pytest.fixture(scope="module")
def sol():
    return solve_riser(FLOW, GAS, MAT, WALL, n_cells=N)


def test_converged(sol):
    assert bool(sol.converged) and int(sol.result) == RESULTS.successful
    assert float(sol.residual) < 1e-12 and 0 < int(sol.iterations) < 40
    assert float(sol.pressure_gradient) < 0


def test_prescribed_fluxes_met(sol):
    r, h = np.asarray(sol.r), FLOW.radius / N
    area = 2.0 / FLOW.radius**2 * r * h  # cell area / (pi R^2)
    ws = np.sum(area * MAT.rho_p * np.asarray(sol.alpha) * np.asarray(sol.solids_velocity))
    wg = np.sum(area * GAS.rho * (1 - np.asarray(sol.alpha)) * np.asarray(sol.gas_velocity))
    assert abs(ws / FLOW.solids_flux - 1) < 1e-10
    assert abs(wg / FLOW.gas_flux - 1) < 1e-10
    np.testing.assert_allclose(np.sum(area * np.asarray(sol.solids_flux_profile)), 20.0, 1e-10)


def test_solids_pressure_uniform(sol):
    p = solids_pressure(sol.alpha, sol.theta, MAT)
    np.testing.assert_allclose(p, float(sol.solids_pressure), rtol=1e-11)
    pw = solids_pressure(sol.alpha_wall, sol.theta_wall, MAT)
    np.testing.assert_allclose(pw, float(sol.solids_pressure), rtol=1e-11)
    assert float(np.ptp(np.asarray(sol.alpha))) > 1e-3  # segregated, not trivially uniform


def test_axial_momentum_balance(sol):
    # pressure force = weight of both phases + wall shear of gas and solids (per radian)
    R, g = FLOW.radius, FLOW.gravity
    h = R / N
    r = np.asarray(sol.r)
    a = np.asarray(sol.alpha)
    weight = np.sum(r * h * ((1 - a) * GAS.rho + a * MAT.rho_p)) * g
    vg = np.asarray(sol.gas_velocity)
    tau_g = (1 - float(sol.alpha_wall)) * GAS.mu * (9 * vg[-1] - vg[-2]) / (3 * h)  # v_g(R)=0
    s = jaxbc.collisional_wall_stress(
        sol.slip, sol.theta_wall, sol.alpha_wall, phi=WALL.phi, rho_p=MAT.rho_p,
        alpha_max=MAT.alpha_max, g0=radial_distribution(sol.alpha_wall, MAT),
    )  # fmt: skip
    np.testing.assert_allclose(float(s), float(sol.solids_wall_shear_stress), rtol=1e-12)
    np.testing.assert_allclose(tau_g, float(sol.gas_wall_shear_stress), rtol=1e-12)
    pressure = 0.5 * R**2 * -float(sol.pressure_gradient)
    assert abs(pressure - weight - R * (tau_g + float(s))) <= 1e-10 * pressure
    b = riser_budgets(sol, FLOW, GAS, MAT, WALL)
    assert abs(float(b["momentum_imbalance"])) <= 1e-10 * float(b["pressure_force"])
    assert float(b["wall_shear"]) > 0 and float(b["weight"]) > 0


def test_granular_energy_balance(sol):
    b = riser_budgets(sol, FLOW, GAS, MAT, WALL)
    terms = [b[k] for k in ("shear_production", "wall_slip_work", "wall_dissipation",
                            "collisional_dissipation", "drag_dissipation")]  # fmt: skip
    assert all(float(t) > 0 for t in terms)
    assert abs(float(b["energy_imbalance"])) <= 1e-10 * max(float(t) for t in terms)
    # the wall terms as jaxbc computes them, independently of the solver's helpers
    d = jaxbc.wall_dissipation(
        sol.slip, sol.theta_wall, sol.alpha_wall, rho_p=MAT.rho_p, alpha_max=MAT.alpha_max,
        e_w=WALL.e_w, g0=radial_distribution(sol.alpha_wall, MAT),
    )  # fmt: skip
    np.testing.assert_allclose(float(b["wall_dissipation"]), FLOW.radius * float(d), rtol=1e-12)


def test_modes_agree(sol):
    # mode (a) at the pressure gradient mode (b) found, started from that solution, returns
    # the gas flux mode (b) was given
    flow = RiserFlow(radius=FLOW.radius, solids_flux=FLOW.solids_flux,
                     pressure_gradient=sol.pressure_gradient)  # fmt: skip
    a = solve_riser(flow, GAS, MAT, WALL, n_cells=N, initial=sol)
    np.testing.assert_allclose(float(a.gas_flux), FLOW.gas_flux, rtol=1e-9)
    np.testing.assert_allclose(a.solids_velocity, sol.solids_velocity, rtol=1e-9)
    np.testing.assert_allclose(float(a.solids_flux), FLOW.solids_flux, rtol=1e-10)
    # and so does its default start (a mode-(b) solve, then mode (a), on the coarse grid):
    # from the homogeneous guess Newton used to find another steady flow at the same dp/dz
    # and W_s, a slower gas and a dense core of solids falling at the axis (W_g < 3.6)
    b = solve_riser(flow, GAS, MAT, WALL, n_cells=N)
    np.testing.assert_allclose(float(b.gas_flux), FLOW.gas_flux, rtol=1e-9)
    np.testing.assert_allclose(float(b.solids_flux), FLOW.solids_flux, rtol=1e-10)


def test_second_order_grid_convergence():
    # Three grids (64, 128, 256 cells). The gas wall layer, sqrt(eps mu_g / beta) ~ 0.6 mm,
    # takes ~ 2.5 cells at N = 64: coarser grids are not yet in the asymptotic range.
    sols = [solve_riser(FLOW, GAS, MAT, WALL, n_cells=n) for n in (64, 128, 256)]
    out = np.array([[float(s.pressure_gradient), float(s.slip), float(s.theta_wall),
                     float(s.axis[1]), float(s.gas_wall_shear_stress)] for s in sols])  # fmt: skip
    d = np.abs(np.diff(out, axis=0))
    orders = np.log2(d[0] / d[1])
    # Measured on 64/128/256: [2.32, 1.58, 2.12, 2.55, 2.34]; on 128/256/512 [2.33, 1.62,
    # 1.95, 2.84, 2.39] and 256/512/1024 [2.14, 1.58, 1.57, 3.50, 2.29] (there the differences,
    # ~1e-6 relative, approach the solver's tolerance). The scheme is second order; the slip
    # converges at a steady 1.6 (+-0.03 over the three triples), a wall-layer effect, not a
    # pre-asymptotic one: bounds at 0.1-0.2 from what was measured on these grids.
    assert np.all(orders[[0, 2, 3, 4]] > 1.9) and np.all(orders < 2.75), orders
    assert 1.45 < orders[1] < 1.75, orders


P_NAMES = ("wall.mu", "wall.e_w", "e", "d_p", "rho_p")
P0 = np.array([0.25, 0.9, 0.9, 1.5e-4, 1500.0])


def outputs(p):
    wall = Wall(mu=p[0], e_w=p[1], method="fit")
    mat = Material(e=p[2], d_p=p[3], rho_p=p[4])
    s = solve_riser(FLOW, GAS, mat, wall, n_cells=N)
    return jnp.stack([s.pressure_gradient, s.slip, s.solids_flux_profile[0],
                      s.solids_flux_profile[N - 3], s.theta_wall])  # fmt: skip


def test_gradients_match_central_differences():
    jac = np.asarray(jax.jit(jax.jacfwd(outputs))(jnp.asarray(P0)))
    assert np.all(np.isfinite(jac))
    for j, name in enumerate(P_NAMES):
        h = 1e-3 * P0[j]

        def at(k, j=j, h=h):
            p = P0.copy()
            p[j] += k * h
            return np.asarray(outputs(p))

        fd = (8 * (at(1) - at(-1)) - (at(2) - at(-2))) / (12 * h)  # fourth-order central
        scale = np.abs(fd) + 1e-3 * np.max(np.abs(fd))
        err = np.max(np.abs(jac[:, j] - fd) / scale)
        assert err < 1e-6, (name, jac[:, j], fd)


@pytest.mark.parametrize(
    "kwargs, name",
    [
        (dict(flow=RiserFlow(solids_flux=-1.0, gas_flux=6.0)), "solids_flux"),
        (dict(flow=RiserFlow(gas_flux=0.0)), "gas_flux"),
        (dict(flow=RiserFlow(pressure_gradient=100.0)), "pressure_gradient"),
        (dict(flow=RiserFlow(radius=0.0, gas_flux=6.0)), "radius"),
        (dict(flow=RiserFlow()), "exactly one"),
        (dict(flow=RiserFlow(gas_flux=6.0, pressure_gradient=-300.0)), "exactly one"),
        (dict(gas=Gas(mu=-1.0)), "gas.mu"),
        (dict(gas=Gas(rho=2000.0)), "gas.rho / rho_p"),
        (dict(material=Material(e=1.2, d_p=1.5e-4)), "e"),
        (dict(material=Material(d_p=0.01)), "d_p / radius"),
        (dict(wall=Wall(e_w=1.5, phi=0.1)), "e_w"),
        (dict(wall=Wall(phi=2.0, e_w=0.9)), "phi"),
        (dict(wall=Wall(mu=-0.1, e_w=0.9)), "mu"),
    ],
)
def test_bad_input_raises(kwargs, name):
    args = dict(flow=FLOW, gas=GAS, material=MAT, wall=WALL) | kwargs
    with pytest.raises(ValueError, match=name):
        solve_riser(args["flow"], args["gas"], args["material"], args["wall"], n_cells=N)


@pytest.mark.parametrize("n_cells", [15, 2, 16.0])
def test_bad_n_cells(n_cells):
    with pytest.raises(ValueError, match="n_cells must be an even integer"):
        solve_riser(FLOW, GAS, MAT, WALL, n_cells=n_cells)


def test_unknown_drag_law():
    with pytest.raises(ValueError, match="drag"):
        Gas(drag="stokes")


def test_result_max_steps_reached():
    s = solve_riser(FLOW, GAS, MAT, WALL, n_cells=N, max_iter=1, throw=False)
    assert int(s.result) == RESULTS.max_steps_reached and not bool(s.converged)
    assert np.all(np.isnan(np.asarray(s.solids_velocity))) and np.isnan(float(s.slip))
    assert np.isnan(float(s.pressure_gradient))
    with pytest.raises(RiserConvergenceError, match="max_steps_reached") as info:
        solve_riser(FLOW, GAS, MAT, WALL, n_cells=N, max_iter=1)
    assert info.value.result == RESULTS.max_steps_reached


def test_result_nonfinite():
    # traced, a NaN input is no ValueError (eagerly it is, tests/test_hard_solvers.py): with
    # throw=False flagged nonfinite, NaN profiles
    solve = jax.jit(lambda w: solve_riser(RiserFlow(radius=0.015, solids_flux=w, gas_flux=6.0),
                                          GAS, MAT, WALL, n_cells=N, throw=False))  # fmt: skip
    s = solve(float("nan"))
    assert int(s.result) == RESULTS.nonfinite and np.all(np.isnan(np.asarray(s.alpha)))
    assert not bool(s.converged) and int(s.iterations) == 0


def test_under_jit_flags_failure():
    solve = jax.jit(
        lambda it: solve_riser(FLOW, GAS, MAT, WALL, n_cells=N, max_iter=it, throw=False)
    )
    s = solve(1)
    assert not bool(s.converged) and np.all(np.isnan(np.asarray(s.theta)))
    assert bool(solve(100).converged)


def test_hard_case_nearly_specular_wall_and_dilute():
    # phi = 1e-3: almost no wall friction on the solids, slip close to the core velocity;
    # a dilute suspension (W_s = 2 kg/m^2/s) on the same grid (no recompilation)
    s = solve_riser(FLOW, GAS, MAT, Wall(phi=1e-3, e_w=0.9), n_cells=N)
    b = riser_budgets(s, FLOW, GAS, MAT, Wall(phi=1e-3, e_w=0.9))
    assert abs(float(b["momentum_imbalance"])) <= 1e-10 * float(b["pressure_force"])
    assert float(s.slip) > 0.9 * float(s.axis[1])  # nearly plug flow of the solids
    dilute = RiserFlow(radius=0.015, solids_flux=2.0, gas_flux=6.0)
    d = solve_riser(dilute, GAS, MAT, WALL, n_cells=N)
    assert float(np.max(d.alpha)) < 1e-3
    assert float(-d.pressure_gradient) < float(-s.pressure_gradient)


def test_drag_laws():
    a, dv = jnp.array([0.01, 0.3]), 0.5
    wy = drag_coefficient(a, dv, GAS, MAT)
    gi = drag_coefficient(a, dv, Gas(drag="gidaspow"), MAT)
    bl = drag_coefficient(a, dv, Gas(drag="gidaspow_blend"), MAT)
    # dilute: Wen–Yu in all three (the blend to 1e-3); dense: Ergun for Gidaspow
    np.testing.assert_allclose(gi[0], wy[0], rtol=1e-14)
    np.testing.assert_allclose(bl[0], wy[0], rtol=2e-2)
    ergun = 150 * 0.09 * GAS.mu / (0.7 * MAT.d_p**2) + 1.75 * 0.3 * GAS.rho * dv / MAT.d_p
    np.testing.assert_allclose(gi[1], ergun, rtol=1e-14)
    # Stokes limit of Wen–Yu: beta -> 18 mu alpha eps^-2.65 / d_p^2 as Re -> 0
    st = drag_coefficient(1e-6, 1e-9, GAS, MAT)
    np.testing.assert_allclose(st, 18 * GAS.mu * 1e-6 / MAT.d_p**2, rtol=1e-5)


def test_direct_start_that_stalls_is_retried_from_the_coarse_grid():
    # 100 cells, mu = 0.2: Newton stalled from the homogeneous guess (max_steps_reached at a
    # residual of 0.33); the eager solve now restarts from the 16-cell solution. Checked by
    # the global momentum and energy balances (independent of the start).
    wall = Wall(mu=0.2, e_w=0.9, method="exact")
    sol = solve_riser(FLOW, GAS, MAT, wall, n_cells=100)
    assert bool(sol.converged)
    b = riser_budgets(sol, FLOW, GAS, MAT, wall)
    assert abs(float(b["momentum_imbalance"])) <= 1e-10 * float(b["pressure_force"])
    terms = [b[k] for k in ("shear_production", "wall_slip_work", "wall_dissipation",
                            "collisional_dissipation", "drag_dissipation")]  # fmt: skip
    assert abs(float(b["energy_imbalance"])) <= 1e-10 * max(float(t) for t in terms)


def test_planar_channel_balances():
    # RiserFlow(geometry="channel"): a slab between walls at x = +-a; the discrete balances
    # per unit depth, recomputed from the profiles (unit face areas, cell widths h)
    a, n = 0.015, 16
    flow = RiserFlow(half_width=a, geometry="channel", solids_flux=20.0, gas_flux=6.0)
    s = solve_riser(flow, GAS, MAT, WALL, n_cells=n)
    h = a / n
    alpha, vs = np.asarray(s.alpha), np.asarray(s.solids_velocity)
    np.testing.assert_allclose(MAT.rho_p * np.mean(alpha * vs), 20.0, rtol=1e-10)
    np.testing.assert_allclose(GAS.rho * np.mean((1 - alpha) * np.asarray(s.gas_velocity)), 6.0,
                               rtol=1e-10)  # fmt: skip
    weight = h * np.sum((1 - alpha) * GAS.rho + alpha * MAT.rho_p) * FLOW.gravity
    shear = float(s.gas_wall_shear_stress + s.solids_wall_shear_stress)
    pressure = a * -float(s.pressure_gradient)
    assert abs(pressure - weight - shear) / pressure < 1e-11
    b = riser_budgets(s, flow, GAS, MAT, WALL)
    assert abs(float(b["energy_imbalance"])) / float(b["collisional_dissipation"]) < 1e-10
    # a slab of half-width a carries the solids with less wall per volume than a pipe of
    # radius a: a smaller pressure drop
    assert 0 < -float(s.pressure_gradient) < 0.7 * 368.7
