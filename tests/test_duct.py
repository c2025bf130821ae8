"""Fully developed gas–solid upflow in a rectangular duct: independent checks.

Symmetry of a square duct under `x <-> y`, a quarter against the full section (with two
different walls), the axial momentum balance of the section recomputed from the returned
fields, the two operating modes against each other, implicit gradients against central
differences, bad inputs, convergence from the default start on 8^2 to 64^2 cells.
"""

import dataclasses

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from jaxbc.couette import solids_pressure
from jaxbc.duct import (
    RESULTS,
    DuctFlow,
    Gas,
    Material,
    Wall,
    duct_budgets,
    solve_duct,
)

MAT = Material(e=0.9, d_p=1.5e-4, rho_p=1500.0)
GAS = Gas(rho=1.2, mu=1.8e-5)
FLOW = DuctFlow(half_width_x=0.015, half_width_y=0.015, solids_flux=20.0, gas_flux=6.0)
WALL = Wall(phi=0.1, e_w=0.9)
#: a second material: phi from collision physics, so x and y walls differ and meet at corners
WALL_MU = Wall(mu=0.3, e_w=0.9, method="exact")


@pytest.fixture(scope="module")
def square():
    return solve_duct(FLOW, GAS, MAT, WALL, n_cells=8)


@pytest.fixture(scope="module")
def mixed():
    return solve_duct(FLOW, GAS, MAT, WALL, WALL_MU, n_cells=8)


def _relative(a, b):
    a, b = np.asarray(a), np.asarray(b)
    return np.max(np.abs(a - b)) / np.max(np.abs(b))


def test_square_duct_symmetric_under_x_y_exchange(square):
    assert bool(square.converged)
    for name in ("gas_velocity", "solids_velocity", "theta", "alpha"):
        v = np.asarray(getattr(square, name))
        assert _relative(v, v.T) < 1e-13, name
    for name in ("slip", "theta", "alpha", "phi", "solids_stress", "gas_stress"):
        np.testing.assert_allclose(getattr(square, f"x_wall_{name}"),
                                   getattr(square, f"y_wall_{name}"), rtol=1e-12)  # fmt: skip
    # the corner region is not trivially uniform: slip falls towards the corner
    slip = np.asarray(square.x_wall_slip[0])
    assert slip[0] > slip[-1] > 0


def test_prescribed_fluxes_and_uniform_pressure(mixed):
    ws = MAT.rho_p * np.mean(np.asarray(mixed.alpha) * np.asarray(mixed.solids_velocity))
    wg = GAS.rho * np.mean((1 - np.asarray(mixed.alpha)) * np.asarray(mixed.gas_velocity))
    assert abs(ws / 20.0 - 1) < 1e-10 and abs(wg / 6.0 - 1) < 1e-10
    np.testing.assert_allclose(solids_pressure(mixed.alpha, mixed.theta, MAT),
                               float(mixed.solids_pressure), rtol=1e-11)  # fmt: skip


def test_each_face_its_own_phi(mixed):
    # collision physics on the y walls: phi varies along the wall with the local slip/Theta
    phi_y = np.asarray(mixed.y_wall_phi[0])
    assert np.ptp(phi_y) > 1e-3 and np.all((phi_y > 0) & (phi_y <= 1))
    np.testing.assert_array_equal(np.asarray(mixed.x_wall_phi), 0.1)
    # the two materials differ, so the square duct is no longer symmetric
    assert _relative(mixed.solids_velocity, np.asarray(mixed.solids_velocity).T) > 1e-3


@pytest.mark.parametrize("which", ["square", "mixed"])
def test_momentum_budget_closes(which, request):
    sol = request.getfixturevalue(which)
    wall_y = WALL if which == "square" else WALL_MU
    b = duct_budgets(sol, FLOW, GAS, MAT, WALL, wall_y)
    # recomputed here from the fields: pressure force = weight + wall shear along the perimeter
    a, h = FLOW.half_width_x, FLOW.half_width_x / 8
    weight = h * h * np.sum((1 - np.asarray(sol.alpha)) * GAS.rho
                            + np.asarray(sol.alpha) * MAT.rho_p) * FLOW.gravity  # fmt: skip
    shear = h * np.sum(np.asarray(sol.x_wall_gas_stress) + np.asarray(sol.x_wall_solids_stress))
    shear += h * np.sum(np.asarray(sol.y_wall_gas_stress) + np.asarray(sol.y_wall_solids_stress))
    pressure = a * a * -float(sol.pressure_gradient)
    assert abs(pressure - weight - shear) / pressure < 1e-11
    assert abs(float(b["momentum_imbalance"])) / float(b["pressure_force"]) < 1e-11
    assert 0 < weight < pressure and shear > 0


def test_quarter_and_full_section_agree(mixed):
    full = solve_duct(FLOW, GAS, MAT, WALL, WALL_MU, n_cells=16, section="full")
    assert bool(full.converged)
    for name in ("gas_velocity", "solids_velocity", "theta", "alpha"):
        v = np.asarray(getattr(full, name))
        assert _relative(v[8:, 8:], getattr(mixed, name)) < 1e-10, name
        # the full section is symmetric about both planes
        assert _relative(v[::-1], v) < 1e-10 and _relative(v[:, ::-1], v) < 1e-10
    for name in ("slip", "phi", "solids_stress"):
        # full: walls [low, high], each along the whole side; quarter: the high wall's half
        np.testing.assert_allclose(
            np.asarray(getattr(full, f"x_wall_{name}"))[1, 8:],
            np.asarray(getattr(mixed, f"x_wall_{name}"))[0],
            rtol=1e-9,
        )
        np.testing.assert_allclose(
            np.asarray(getattr(full, f"y_wall_{name}"))[1, 8:],
            np.asarray(getattr(mixed, f"y_wall_{name}"))[0],
            rtol=1e-9,
        )
    np.testing.assert_allclose(float(full.pressure_gradient), float(mixed.pressure_gradient),
                               rtol=1e-11)  # fmt: skip


# krylov: implicit derivatives by GMRES on J (forward) and on J^T with the transposed
# preconditioner (reverse)
@pytest.mark.parametrize("linear_solver", ["auto", "krylov"])
def test_gradient_wrt_wall_friction_matches_central_differences(linear_solver):
    def outputs(mu):
        wall = Wall(mu=mu, e_w=0.9, method="exact")
        s = solve_duct(FLOW, GAS, MAT, WALL, wall, n_cells=8, linear_solver=linear_solver)
        return jnp.stack([s.pressure_gradient, s.y_wall_slip[0, 0], s.x_wall_slip[0, 3]])

    mu0, h = 0.3, 1e-3
    jvp = np.asarray(jax.jacfwd(outputs)(jnp.asarray(mu0)))
    grad = float(jax.grad(lambda m: outputs(m)[0])(jnp.asarray(mu0)))
    f = lambda m: np.asarray(outputs(jnp.asarray(m)))  # noqa: E731
    fd = (8 * (f(mu0 + h) - f(mu0 - h)) - (f(mu0 + 2 * h) - f(mu0 - 2 * h))) / (12 * h)
    np.testing.assert_allclose(jvp, fd, rtol=1e-6)
    np.testing.assert_allclose(grad, fd[0], rtol=1e-6)
    assert np.all(np.abs(fd) > 1e-3)  # the walls' friction moves all three


@pytest.mark.parametrize(
    ("change", "name"),
    [
        (dict(solids_flux=-1.0), "solids_flux"),
        (dict(gas_flux=float("nan")), "gas_flux"),
        (dict(half_width_y=0.0), "half_width_y"),
        (dict(half_width_x=1e-4), "d_p / half_width_x"),
        (dict(gravity=float("inf")), "gravity"),
    ],
)
def test_bad_inputs_raise(change, name):
    with pytest.raises(ValueError, match=name.replace("/", ".")):
        solve_duct(dataclasses.replace(FLOW, **change), GAS, MAT, WALL)


def test_bad_arguments_raise():
    with pytest.raises(ValueError, match="exactly one"):
        solve_duct(DuctFlow(pressure_gradient=-300.0, gas_flux=6.0), GAS, MAT, WALL)
    for n in (5, 2, (8, 7), (8,), 8.0, True):
        with pytest.raises(ValueError, match="n_cells"):
            solve_duct(FLOW, GAS, MAT, WALL, n_cells=n)
    with pytest.raises(ValueError, match="section"):
        solve_duct(FLOW, GAS, MAT, WALL, section="eighth")
    with pytest.raises(ValueError, match="wall_y"):
        solve_duct(FLOW, GAS, MAT, WALL, "steel")
    with pytest.raises(ValueError, match="wall_y.e_w"):
        solve_duct(FLOW, GAS, MAT, WALL, Wall(phi=0.1, e_w=1.5))


def test_traced_bad_input_is_nonfinite():
    def run(ws):
        flow = DuctFlow(solids_flux=ws, gas_flux=6.0)
        return solve_duct(flow, GAS, MAT, WALL, n_cells=4, throw=False)

    s = jax.jit(run)(jnp.asarray([-1.0, jnp.nan])[0])
    assert int(s.result) == RESULTS.nonfinite and not bool(s.converged)
    assert np.all(np.isnan(np.asarray(s.alpha))) and np.isnan(float(s.pressure_gradient))
    s = jax.jit(run)(jnp.asarray(jnp.nan))
    assert int(s.result) == RESULTS.nonfinite


@pytest.mark.parametrize("n", [16, 32, 64])
def test_converges_from_the_default_start(n, square):
    sol = solve_duct(FLOW, GAS, MAT, WALL, n_cells=n)
    assert bool(sol.converged) and int(sol.iterations) < 40
    b = duct_budgets(sol, FLOW, GAS, MAT, WALL)
    assert abs(float(b["momentum_imbalance"])) / float(b["pressure_force"]) < 1e-11
    # refinement moves dp/dz by less than the 8-cell grid's error
    assert abs(float(sol.pressure_gradient) / float(square.pressure_gradient) - 1) < 0.1


def test_pressure_gradient_given_returns_the_gas_flux(square):
    # started from the W_g = 6 flow (from the default start, at this dp/dz Newton finds
    # another steady state, W_g = 2.72 kg/m^2/s on 8^2 cells, as the riser's mode (a) can)
    flow = DuctFlow(solids_flux=20.0, pressure_gradient=float(square.pressure_gradient))
    sol = solve_duct(flow, GAS, MAT, WALL, n_cells=8, initial=square)
    assert bool(sol.converged)
    np.testing.assert_allclose(float(sol.gas_flux), 6.0, rtol=1e-9)
    assert _relative(sol.solids_velocity, square.solids_velocity) < 1e-9
    # continuation: a solve started from a solution converges at once
    again = solve_duct(FLOW, GAS, MAT, WALL, n_cells=8, initial=square)
    assert int(again.iterations) <= 2 and bool(again.converged)


def test_krylov_solver_agrees_with_the_direct_solver(mixed):
    # the same discrete equations through GMRES (the default from 16^2): the direct solve's
    # root to the Newton tolerance, every budget closed
    sol = solve_duct(FLOW, GAS, MAT, WALL, WALL_MU, n_cells=8, linear_solver="krylov")
    assert bool(sol.converged)
    for name in ("gas_velocity", "solids_velocity", "theta", "alpha", "y_wall_phi"):
        assert _relative(getattr(sol, name), getattr(mixed, name)) < 1e-11, name
    np.testing.assert_allclose(float(sol.pressure_gradient), float(mixed.pressure_gradient),
                               rtol=1e-12)  # fmt: skip
    b = duct_budgets(sol, FLOW, GAS, MAT, WALL, WALL_MU)
    assert abs(float(b["momentum_imbalance"])) / float(b["pressure_force"]) < 1e-11


def test_bad_linear_solver_raises():
    with pytest.raises(ValueError, match="linear_solver"):
        solve_duct(FLOW, GAS, MAT, WALL, linear_solver="cholesky")


def test_krylov_derivative_solve_that_does_not_converge_is_nan():
    # a derivative's GMRES solve that runs out of restarts gave a plausible, wrong vector (no
    # failure is reported by GMRES): it is NaN. A 1-D Laplacian of 200 unknowns, no
    # preconditioner: 2 Krylov vectors, 1 restart cannot reach 1e-11; 200 vectors can
    from jaxbc._src.solvers.krylov import GridKrylovSolver

    n = 200
    A = 2.0 * np.eye(n) - np.eye(n, k=1) - np.eye(n, k=-1)
    b = jnp.asarray(np.random.default_rng(0).standard_normal(n))
    args = dict(shape=(1, 1), n_border=0, bandwidth=1, transient=np.zeros(1, bool),
                dtype=jnp.float64, grid=(1, 1))  # fmt: skip
    matvec, identity = (lambda v: jnp.asarray(A) @ v), (lambda v: v)
    short = GridKrylovSolver(**args, restart=2, max_restarts=1)
    assert np.isnan(np.asarray(short._gmres(matvec, identity, b, 1e-11, checked=True))).all()
    assert np.isfinite(np.asarray(short._gmres(matvec, identity, b, 1e-11))).all()  # a step
    full = GridKrylovSolver(**args, restart=n, max_restarts=2)
    x = np.asarray(full._gmres(matvec, identity, b, 1e-11, checked=True))
    np.testing.assert_allclose(x, np.linalg.solve(A, np.asarray(b)), rtol=1e-7)


def _continued(mus, n):
    """The solution at `mus[-1]` by continuation in the friction of an exact wall on every
    face, each step started from the previous root (from `mu = 5`, which converges from the
    default start): a start independent of the default start and its retry."""
    sol = None
    for mu in mus:
        wall = Wall(mu=mu, e_w=0.9, method="exact")
        sol = solve_duct(FLOW, GAS, MAT, wall, wall, n_cells=n, initial=sol)
    return sol


@pytest.mark.parametrize("n", [8, 16])
@pytest.mark.parametrize("mu", [0.0, 0.3])
def test_exact_wall_on_every_face_converges_from_the_default_start(mu, n):
    # Wall(mu, "exact") on both families used to stall (line_search_failed after 26-52
    # steps on 8^2 cells): the wall energy rows, scaled by their own conductive flux, were
    # flat where the slip work is small (identically 1 at S = 0). Checks independent of the
    # start: the section's momentum balance, x <-> y symmetry, and (8^2) the same root as a
    # continuation in mu from mu = 5.
    wall = Wall(mu=mu, e_w=0.9, method="exact")
    sol = solve_duct(FLOW, GAS, MAT, wall, wall, n_cells=n)
    assert bool(sol.converged)
    b = duct_budgets(sol, FLOW, GAS, MAT, wall, wall)
    assert abs(float(b["momentum_imbalance"])) / float(b["pressure_force"]) < 1e-11
    for name in ("gas_velocity", "solids_velocity", "theta", "alpha"):
        v = np.asarray(getattr(sol, name))
        assert _relative(v, v.T) < 1e-12, name
    for name in ("slip", "theta", "alpha", "phi", "solids_stress"):
        np.testing.assert_allclose(getattr(sol, f"x_wall_{name}"),
                                   getattr(sol, f"y_wall_{name}"), rtol=1e-11)  # fmt: skip
    if mu == 0.0:  # frictionless: no solids stress at the walls, phi = 0
        assert np.all(np.asarray(sol.x_wall_solids_stress) == 0.0)
    if n == 8:
        path = (5.0, 2.0, 1.0, 0.5, 0.3) + ((0.1, 0.03, 0.01, 0.0) if mu == 0.0 else ())
        ref = _continued(path, n)
        assert _relative(sol.pressure_gradient, ref.pressure_gradient) < 1e-10
        for name in ("solids_velocity", "theta", "alpha", "x_wall_slip", "x_wall_theta"):
            assert _relative(getattr(sol, name), getattr(ref, name)) < 1e-9, name


def test_a_coarse_grids_solution_starts_a_finer_grid(square):
    # initial= on another grid of the same section: interpolated (the retry's start)
    sol = solve_duct(FLOW, GAS, MAT, WALL, n_cells=16, initial=square)
    direct = solve_duct(FLOW, GAS, MAT, WALL, n_cells=16)
    assert bool(sol.converged) and int(sol.iterations) < int(direct.iterations)
    assert _relative(sol.solids_velocity, direct.solids_velocity) < 1e-10
    with pytest.raises(ValueError, match="initial"):
        solve_duct(FLOW, GAS, MAT, WALL, n_cells=16, section="half", initial=square)
