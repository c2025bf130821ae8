"""Fully developed gas–solid upflow in a rectangular duct: independent checks.

Symmetry of a square duct under `x <-> y`, a quarter against the full section (with two
different walls), the axial momentum and granular energy balances of the section recomputed
from the returned fields, a wide duct's mid-width against the planar channel of the riser,
float32 against float64, the two operating modes against each other, implicit gradients
against central differences, bad inputs, convergence from the default start on 8^2 to 64^2
cells. The discrete operator's order: tests/test_duct_operator.py.
"""

import dataclasses

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from jaxbc.couette import shear_viscosity, solids_pressure
from jaxbc.duct import (
    RESULTS,
    DuctFlow,
    DuctSolution,
    Gas,
    Material,
    Wall,
    duct_budgets,
    solve_duct,
)
from jaxbc.riser import RiserFlow, solve_riser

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


@pytest.mark.parametrize("which", ["square", "mixed"])
def test_energy_budget_closes(which, request):
    # summed over the cells the energy rows telescope: shear production + net wall flux
    # (v S - D, Eq. 28) = collisional + drag dissipation. Each cell's row, divided by the
    # magnitudes it cancels from, is within tol = 1e-12 (plus its rounding bound) at the
    # root, and the rows' magnitudes sum to a few times the largest term: 1e-10 of it holds
    # (measured 2.5e-13 square, 7e-15 mixed)
    sol = request.getfixturevalue(which)
    wall_y = WALL if which == "square" else WALL_MU
    b = duct_budgets(sol, FLOW, GAS, MAT, WALL, wall_y)
    terms = [float(b[k]) for k in ("shear_production", "wall_slip_work", "wall_dissipation",
                                   "collisional_dissipation", "drag_dissipation")]  # fmt: skip
    assert all(t > 0 for t in terms)
    assert abs(float(b["energy_imbalance"])) < 1e-10 * max(terms)
    # the production recomputed here as the telescoped face sum: interior faces mean(mu_s)
    # (dv)^2 / h, wall faces -S (v_w - v_1) (the wall law's S, not the solver's gradient)
    h = FLOW.half_width_x / 8
    vs, mu = np.asarray(sol.solids_velocity), np.asarray(shear_viscosity(sol.alpha, sol.theta,
                                                                         MAT))  # fmt: skip
    prod = sum(np.sum(0.5 * (np.take(mu, range(1, 8), k) + np.take(mu, range(7), k))
                      * np.diff(vs, axis=k) ** 2) for k in (0, 1))  # fmt: skip
    prod -= h * np.sum(np.asarray(sol.x_wall_solids_stress[0]) * (np.asarray(sol.x_wall_slip[0])
                                                                  - vs[-1]))  # fmt: skip
    prod -= h * np.sum(np.asarray(sol.y_wall_solids_stress[0]) * (np.asarray(sol.y_wall_slip[0])
                                                                  - vs[:, -1]))  # fmt: skip
    np.testing.assert_allclose(prod, terms[0], rtol=1e-10)
    imbalance = prod + terms[1] - terms[2] - terms[3] - terms[4]
    assert abs(imbalance) < 1e-10 * max(terms)


def test_float32_agrees_with_float64(square):
    # every input float32: the solve converges in float32 and the fields agree with float64
    # to the float32 solve's tolerance, 1e-4 on rows scaled by their magnitudes (where Newton
    # stops inside it depends on the path: 4.6e-7 in theta before the wall energy rows were
    # rescaled, 1.6e-5 after; dp/dz 8e-9)
    f32 = lambda tree: jax.tree_util.tree_map(np.float32, tree)  # noqa: E731
    sol = solve_duct(f32(FLOW), f32(GAS), f32(MAT), f32(WALL), n_cells=8)
    assert bool(sol.converged) and sol.alpha.dtype == jnp.float32
    for name in ("gas_velocity", "solids_velocity", "theta", "alpha", "x_wall_slip"):
        assert getattr(sol, name).dtype == jnp.float32
        assert _relative(getattr(sol, name), getattr(square, name)) < 1e-4, name
    np.testing.assert_allclose(float(sol.pressure_gradient), float(square.pressure_gradient),
                               rtol=1e-4)  # fmt: skip


def _extruded(channel, ny, b):
    """The channel's profile along x repeated on every cell line in y, as a duct start."""
    nx = channel.r.shape[0]
    rep = lambda v: jnp.repeat(jnp.asarray(v)[:, None], ny, 1)  # noqa: E731
    zx, zy = jnp.zeros((1, ny)), jnp.zeros((1, nx))
    along = lambda v: jnp.full((1, ny), v)  # noqa: E731
    return DuctSolution(
        x=channel.r, y=(jnp.arange(ny) + 0.5) * b / ny,
        gas_velocity=rep(channel.gas_velocity), solids_velocity=rep(channel.solids_velocity),
        theta=rep(channel.theta), alpha=rep(channel.alpha),
        solids_flux_profile=rep(channel.solids_flux_profile),
        x_wall_slip=along(channel.slip), x_wall_theta=along(channel.theta_wall),
        x_wall_alpha=along(channel.alpha_wall), x_wall_phi=zx, x_wall_solids_stress=zx,
        x_wall_gas_stress=zx, y_wall_slip=channel.solids_velocity[None],
        y_wall_theta=channel.theta[None], y_wall_alpha=channel.alpha[None], y_wall_phi=zy,
        y_wall_solids_stress=zy, y_wall_gas_stress=zy,
        pressure_gradient=channel.pressure_gradient, solids_pressure=channel.solids_pressure,
        gas_flux=channel.gas_flux, solids_flux=channel.solids_flux,
        converged=channel.converged, iterations=channel.iterations,
        residual=channel.residual, result=channel.result,
    )  # fmt: skip


def test_wide_duct_mid_width_is_the_planar_channel():
    # b = 50 a. Along x the duct's discretisation is the channel's (riser, geometry="channel",
    # the same 8 cells, symmetry plane and one-sided wall gradient), so where the y
    # derivatives vanish a duct's cell line solves the channel's discrete equations exactly.
    # 8 cells in y (each 6.25 a wide) suffice: the y walls' influence falls by a factor 20-80
    # a cell (measured), so at the mid-width line, 7 cells from the y wall, it is below
    # rounding; the end region itself is not resolved (nor needed here).
    # Fluxes: a duct at given section-mean fluxes carries, at mid-width, not those fluxes
    # (the end region near the y walls carries less solids: at b = 50 a the mid-width
    # line's W_s is 20.37, not 20, and its alpha is 2.7 % above the channel at the means,
    # an O(end region / b) effect). So the channel is solved at the mid-width line's own
    # fluxes (two numbers read from the duct); then its dp/dz (an output) and its whole
    # profile must be the duct's: to rounding (measured 8e-15 for dp/dz, 2e-15 for the
    # fields). Asserted 1e-10, the Newton tolerance's reach; the channel's own
    # discretisation error is far larger (dp/dz -180.7 on 8 cells against -186.4 on 32).
    a, b = 0.015, 0.75
    channel = lambda ws, wg: solve_riser(RiserFlow(half_width=a, geometry="channel",  # noqa: E731
                                                   solids_flux=ws, gas_flux=wg),
                                         GAS, MAT, WALL, n_cells=8)  # fmt: skip
    start = channel(20.0, 6.0)
    flow = DuctFlow(half_width_x=a, half_width_y=b, solids_flux=20.0, gas_flux=6.0)
    sol = solve_duct(flow, GAS, MAT, WALL, n_cells=8, initial=_extruded(start, 8, b))
    assert bool(sol.converged)
    al, vs, vg = (np.asarray(v)[:, 0] for v in (sol.alpha, sol.solids_velocity,
                                               sol.gas_velocity))  # fmt: skip
    ws, wg = MAT.rho_p * np.mean(al * vs), GAS.rho * np.mean((1 - al) * vg)
    assert 0.01 < ws / 20.0 - 1 < 0.05  # the mid-width line is not the section mean
    mid = channel(ws, wg)
    np.testing.assert_allclose(float(sol.pressure_gradient), float(mid.pressure_gradient),
                               rtol=1e-10)  # fmt: skip
    for name in ("gas_velocity", "solids_velocity", "theta", "alpha"):
        assert _relative(np.asarray(getattr(sol, name))[:, 0], getattr(mid, name)) < 1e-10
    np.testing.assert_allclose(float(sol.x_wall_slip[0, 0]), float(mid.slip), rtol=1e-10)
    # and the y walls matter: the line beside them is not the channel
    assert _relative(np.asarray(sol.alpha)[:, -1], mid.alpha) > 0.1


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
    # the budgets of the full section (walls on both sides of each axis) are four quarters'
    b = duct_budgets(full, FLOW, GAS, MAT, WALL, WALL_MU)
    q = duct_budgets(mixed, FLOW, GAS, MAT, WALL, WALL_MU)
    for key in ("shear_production", "wall_slip_work", "collisional_dissipation"):
        np.testing.assert_allclose(float(b[key]), 4 * float(q[key]), rtol=1e-9)
    assert abs(float(b["energy_imbalance"])) < 1e-10 * float(b["wall_slip_work"])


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
