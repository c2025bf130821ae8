"""Granular plane Couette flow between Johnson–Jackson walls: independent checks.

Conservation laws evaluated from the returned profiles with the public closures and the core
wall terms, grid convergence, central finite differences of the converged solution.
"""

import math

import jax
import jax.numpy as jnp
import numpy as np
import pytest

import jaxbc
from jaxbc._src.solvers import walls as walls_impl
from jaxbc.couette import (
    RESULTS,
    CouetteConvergenceError,
    CouetteFlow,
    Material,
    Wall,
    dissipation_rate,
    radial_distribution,
    shear_viscosity,
    solids_pressure,
    solve_couette,
)
from jaxbc.methods import Fit
from tests.compile_count import count_compilations

FLOW = CouetteFlow(wall_speed=1.5, gap=0.02, alpha_mean=0.3)
MAT = Material(e=0.9, d_p=1e-3, rho_p=2500.0)
# Different wall models on the two walls: exact phi' with spin below, Eq. 43/44 above.
BOTTOM = Wall(mu=0.25, e_w=0.9, method="exact", spin=True)
TOP = Wall(mu=0.4, e_w=0.8, method="fit")


@pytest.fixture(scope="module")
def sol32():
    return solve_couette(FLOW, MAT, BOTTOM, TOP, n_cells=32)


def wall_stress(u_slip, theta, alpha, wall, dudn):
    """Core Eq. 30 at a wall state (the solver's slip condition, evaluated independently)."""
    kw = dict(rho_p=MAT.rho_p, alpha_max=MAT.alpha_max, g0=radial_distribution(alpha, MAT))
    if wall.spin:
        kw.update(d_p=MAT.d_p, dudn=dudn)
    return jaxbc.collisional_wall_stress(
        u_slip, theta, alpha, mu=wall.mu, e_w=wall.e_w, method=wall.method, **kw
    )


def face_stresses(s):
    """Shear stress on every face from the profiles: centred inside, one-sided at the walls."""
    n = s.u.shape[0]
    h = FLOW.gap / n
    mu = shear_viscosity(s.alpha, s.theta, MAT)
    mu_w = shear_viscosity(s.alpha_wall, s.theta_wall, MAT)
    inner = 0.5 * (mu[1:] + mu[:-1]) * np.diff(s.u) / h
    du_b = (9 * s.u[0] - s.u[1] - 8 * s.u_wall[0]) / (3 * h)
    du_t = (8 * s.u_wall[1] - 9 * s.u[-1] + s.u[-2]) / (3 * h)
    return np.concatenate([[mu_w[0] * du_b], inner, [mu_w[1] * du_t]]), du_b, du_t


def test_converged_solution_reports_success(sol32):
    # merged from test_converged: the flags, the code, and throw=False changes nothing
    assert bool(sol32.converged) and int(sol32.result) == RESULTS.successful
    assert float(sol32.residual) < 1e-12 and 0 < int(sol32.iterations) < 30
    s = solve_couette(FLOW, MAT, BOTTOM, TOP, n_cells=32, throw=False)
    np.testing.assert_array_equal(np.asarray(s.u), np.asarray(sol32.u))


def test_shear_stress_uniform_and_equal_to_wall_stress(sol32):
    s = sol32
    tau, du_b, du_t = face_stresses(s)
    ref = float(s.wall_shear_stress[0])
    assert ref > 0
    np.testing.assert_allclose(tau, ref, rtol=1e-10)
    # slip conditions (Eq. 31) with the core wall stress; the top slip gradient into the flow
    s_b = wall_stress(s.slip[0], s.theta_wall[0], s.alpha_wall[0], BOTTOM, du_b)
    s_t = wall_stress(s.slip[1], s.theta_wall[1], s.alpha_wall[1], TOP, -du_t)
    np.testing.assert_allclose([float(s_b), -float(s_t)], ref, rtol=1e-10)


def test_pressure_uniform(sol32):
    s = sol32
    p_cells = solids_pressure(s.alpha, s.theta, MAT)
    p_walls = solids_pressure(s.alpha_wall, s.theta_wall, MAT)
    np.testing.assert_allclose(p_cells, float(s.pressure), rtol=1e-11)
    np.testing.assert_allclose(p_walls, float(s.pressure), rtol=1e-11)
    np.testing.assert_allclose(np.mean(s.alpha), FLOW.alpha_mean, rtol=1e-12)
    # not trivially uniform: the walls are energy sources, the core denser
    assert float(np.ptp(s.alpha)) > 0.05


def test_global_energy_balance(sol32):
    s = sol32
    n = s.u.shape[0]
    h = FLOW.gap / n
    _, du_b, du_t = face_stresses(s)
    work = FLOW.wall_speed * -float(
        wall_stress(s.slip[1], s.theta_wall[1], s.alpha_wall[1], TOP, -du_t)
    )
    bulk = h * float(np.sum(dissipation_rate(s.alpha, s.theta, MAT)))
    walls = [
        float(
            jaxbc.wall_dissipation(
                s.slip[i],
                s.theta_wall[i],
                s.alpha_wall[i],
                rho_p=MAT.rho_p,
                alpha_max=MAT.alpha_max,
                e_w=w.e_w,
                g0=radial_distribution(s.alpha_wall[i], MAT),
            )
        )
        for i, w in enumerate((BOTTOM, TOP))
    ]
    assert abs(work - bulk - sum(walls)) <= 1e-8 * work
    budget = jaxbc.couette.energy_budget(s, FLOW, MAT, BOTTOM, TOP)
    assert abs(float(budget["imbalance"])) <= 1e-8 * work


def test_slip_second_order_grid_convergence(sol32):
    slips = [np.asarray(solve_couette(FLOW, MAT, BOTTOM, TOP, n_cells=16).slip)]
    slips += [np.asarray(sol32.slip)]
    slips += [np.asarray(solve_couette(FLOW, MAT, BOTTOM, TOP, n_cells=n).slip) for n in (64, 128)]
    d = np.abs(np.diff(np.array(slips), axis=0))
    orders = np.log2(d[:-1] / d[1:])
    assert np.all(orders[-1] > 1.85) and np.all(orders[-1] < 2.15), orders
    assert np.all(orders > 1.7), orders


PARAMS = ("bottom.mu", "bottom.e_w", "top.mu", "top.e_w", "e", "d_p", "U_w", "alpha_mean")
P0 = np.array([0.25, 0.9, 0.4, 0.8, 0.9, 1e-3, 1.5, 0.3])


def outputs(p, n_cells=32):
    bottom = Wall(mu=p[0], e_w=p[1], method="exact", spin=True)
    top = Wall(mu=p[2], e_w=p[3], method="fit")
    mat = Material(e=p[4], d_p=p[5], rho_p=2500.0)
    flow = CouetteFlow(wall_speed=p[6], gap=0.02, alpha_mean=p[7])
    s = solve_couette(flow, mat, bottom, top, n_cells=n_cells)
    return jnp.stack([s.slip[0], s.slip[1], s.wall_shear_stress[0], s.theta_wall[0], s.u[5]])


def test_gradients_match_central_differences():
    jac = np.asarray(jax.jit(jax.jacrev(outputs))(jnp.asarray(P0)))
    assert np.all(np.isfinite(jac))
    for j, name in enumerate(PARAMS):
        h = 1e-3 * P0[j]

        def at(k, j=j, h=h):
            p = P0.copy()
            p[j] += k * h
            return np.asarray(outputs(p))

        fd = (8 * (at(1) - at(-1)) - (at(2) - at(-2))) / (12 * h)  # fourth-order central
        scale = np.abs(fd) + 1e-3 * np.max(np.abs(fd))  # components that barely move
        err = np.max(np.abs(jac[:, j] - fd) / scale)
        assert err < 1e-6, (name, jac[:, j], fd)


def test_non_convergence_is_reported_eager():
    with pytest.raises(CouetteConvergenceError, match="did not converge"):
        solve_couette(FLOW, MAT, BOTTOM, TOP, n_cells=32, max_iter=1)


@pytest.mark.parametrize(
    "kwargs, message",
    [
        (dict(bottom=Wall(mu=0.3, e_w=1.5)), r"^bottom\.e_w must lie in \[0, 1\]; got 1\.5"),
        (dict(flow=CouetteFlow(alpha_mean=0.7)), r"^alpha_mean must lie in \(0, 0\.65\); got 0\.7"),
        (dict(material=Material(e=0.0)), r"^e must lie in \(0, 1\]; got 0\.0"),
        (dict(bottom=Wall(mu=-0.1, e_w=0.9)), r"^bottom\.mu must lie in \[0, inf\); got -0\.1"),
    ],
)
def test_bad_input_raises(kwargs, message):
    args = dict(flow=FLOW, material=MAT, bottom=TOP) | kwargs
    with pytest.raises(ValueError, match=message):
        solve_couette(args["flow"], args["material"], args["bottom"], n_cells=16)


@pytest.mark.parametrize("n_cells", [15, 2, 16.0])
def test_bad_n_cells_raises(n_cells):
    with pytest.raises(ValueError, match="n_cells must be an even integer"):
        solve_couette(FLOW, MAT, TOP, n_cells=n_cells)


def test_closures_dilute_limits():
    # Chapman–Enskog dilute elastic limits of Lun et al. (1984)
    mat = Material(e=1.0, d_p=1e-3, rho_p=2500.0, lun_alpha=1.0, radial="carnahan_starling")
    theta, a = 0.01, 1e-9
    mu0 = 5 / 96 * 2500.0 * 1e-3 * math.sqrt(math.pi * theta)
    np.testing.assert_allclose(shear_viscosity(a, theta, mat), mu0, rtol=1e-6)
    np.testing.assert_allclose(solids_pressure(a, theta, mat), 2500.0 * a * theta, rtol=1e-6)
    assert float(dissipation_rate(0.3, theta, mat)) == 0.0
    # Carnahan–Starling g0 at alpha = 0.3: (1 - 0.15)/0.7^3
    cs = Material(radial="carnahan_starling")
    np.testing.assert_allclose(radial_distribution(0.3, cs), 0.85 / 0.343, rtol=1e-14)


def test_under_jit_flag_and_carnahan_starling_constant_phi():
    mat = Material(radial="carnahan_starling")
    wall = Wall(e_w=0.9, phi=0.3, method="constant")
    solve = jax.jit(lambda it: solve_couette(FLOW, mat, wall, n_cells=16, max_iter=it, throw=False))
    s = solve(1)  # too few iterations: flagged, and no plausible numbers
    assert not bool(s.converged)
    assert int(s.result) == RESULTS.max_steps_reached
    assert np.all(np.isnan(np.asarray(s.u))) and np.isnan(float(s.pressure))
    s = solve(60)
    assert bool(s.converged) and int(s.result) == RESULTS.successful
    b = jaxbc.couette.energy_budget(s, FLOW, mat, wall)
    assert abs(float(b["imbalance"])) <= 1e-8 * float(b["wall_work"])
    np.testing.assert_allclose(s.slip[0], -s.slip[1], rtol=1e-9)  # symmetric walls


def test_result_max_steps_reached():
    s = solve_couette(FLOW, MAT, BOTTOM, TOP, n_cells=32, max_iter=1, throw=False)
    assert int(s.result) == RESULTS.max_steps_reached and int(s.iterations) == 1
    assert not bool(s.converged) and float(s.residual) > 1e-12
    assert np.all(np.isnan(np.asarray(s.u))) and np.all(np.isnan(np.asarray(s.slip)))
    with pytest.raises(CouetteConvergenceError, match="max_steps_reached") as info:
        solve_couette(FLOW, MAT, BOTTOM, TOP, n_cells=32, max_iter=1)
    assert info.value.result == RESULTS.max_steps_reached
    assert int(info.value.solution.result) == RESULTS.max_steps_reached


def test_result_nonfinite():
    # a traced NaN input is not a ValueError (eagerly it is, tests/test_hard_solvers.py): with
    # throw=False the solve stops at once and says why
    solve = jax.jit(lambda a: solve_couette(CouetteFlow(1.5, 0.02, a), MAT, BOTTOM, TOP,
                                            n_cells=32, throw=False))  # fmt: skip
    s = solve(float("nan"))
    assert int(s.result) == RESULTS.nonfinite and int(s.iterations) == 0  # no step taken
    assert not bool(s.converged) and np.all(np.isnan(np.asarray(s.theta)))


def test_wall_phi_means_constant_specularity():
    a = solve_couette(FLOW, MAT, Wall(e_w=0.9, phi=0.3), n_cells=16)
    b = solve_couette(FLOW, MAT, Wall(e_w=0.9, phi=0.3, method="constant"), n_cells=16)
    assert int(a.result) == RESULTS.successful
    np.testing.assert_array_equal(np.asarray(a.u), np.asarray(b.u))


@pytest.mark.parametrize("method", ["exact", "fit", "series"])
def test_wall_phi_with_method_conflicts(method):
    with pytest.raises(ValueError, match="conflicts with method"):
        Wall(mu=0.3, e_w=0.9, phi=0.3, method=method)


def test_wall_constant_alias_needs_phi_and_law_is_a_name():
    with pytest.raises(ValueError, match=r"^Wall: method='constant' needs phi"):
        Wall(e_w=0.9, method="constant")
    with pytest.raises(ValueError, match=r"^Wall.law must be a law name"):
        Wall(mu=0.3, e_w=0.9, law=jaxbc.WuEtAl(0.3, 0.9))


def test_wall_holds_a_method_object_whose_parameters_are_leaves():
    # a name becomes the method object; Fit(phi0=...) is differentiable through the wall
    assert Wall(mu=0.3, e_w=0.9, method="fit").method == Fit()
    assert Wall(mu=0.3, e_w=0.9).method == jaxbc.methods.Exact()  # auto, rigid, planar
    assert Wall(mu=0.3, e_w=0.9, law="wu").method == jaxbc.methods.Quadrature()
    wall = Wall(mu=0.3, e_w=0.9, method=Fit(phi0=0.08))
    leaves = jax.tree_util.tree_leaves(wall)
    assert len(leaves) == 3 and float(leaves[-1]) == pytest.approx(0.08)
    # the structure (the jit key) holds the method and the static fields, not the values: a
    # wall with other mu, e_w and phi0 reuses a compiled solve, another method does not
    other = Wall(mu=0.5, e_w=0.7, method=Fit(phi0=0.1))
    same = jax.tree_util.tree_structure(wall) == jax.tree_util.tree_structure(other)
    assert same and hash(jax.tree_util.tree_structure(wall)) == hash(
        jax.tree_util.tree_structure(other)
    )
    exact = Wall(mu=0.3, e_w=0.9, method="exact")
    assert jax.tree_util.tree_structure(exact) != jax.tree_util.tree_structure(wall)


def test_method_object_passed_unchanged(monkeypatch):
    # The solver keeps no list of methods: whatever Wall.method holds reaches the wall terms.
    seen = []
    real = walls_impl.phi_prime_in_range

    def spy(method, r, k, law, kinematics):
        seen.append((method, type(law).__name__))
        return real(method, r, k, law, kinematics)

    monkeypatch.setattr(walls_impl, "phi_prime_in_range", spy)
    wall = Wall(mu=0.3, e_w=0.9, method=Fit(), law="rigid")
    s = solve_couette(FLOW, MAT, wall, TOP, n_cells=32)
    assert any(isinstance(m, Fit) and law == "RigidBody" for m, law in seen)
    ref = solve_couette(FLOW, MAT, Wall(mu=0.3, e_w=0.9, method="fit"), TOP, n_cells=32)
    np.testing.assert_allclose(np.asarray(s.u), np.asarray(ref.u), rtol=1e-13)


def test_unknown_method_rejected():
    with pytest.raises(ValueError, match="unknown method 'bogus'"):
        Wall(mu=0.3, e_w=0.9, method="bogus")


def test_wall_model_in_the_solver_agrees_with_its_accurate_method():
    # a 1e-10 wall model (Wu et al.) against the quadrature it was built from: the profiles
    # agree to 1e-9 (notebooks/couette.ipynb runs the full-kinematics Wu wall in the solver)
    law = jaxbc.WuEtAl(0.3, 0.9)
    model = jaxbc.wall_model(law, rtol=1e-10)
    a = solve_couette(FLOW, MAT, Wall(mu=0.3, e_w=0.9, law="wu", method=model), n_cells=32)
    b = solve_couette(FLOW, MAT, Wall(mu=0.3, e_w=0.9, law="wu", method="quadrature"), n_cells=32)
    for f in ("u", "theta", "alpha"):
        x, y = np.asarray(getattr(a, f)), np.asarray(getattr(b, f))
        assert np.max(np.abs(x / y - 1)) < 1e-9, f
    with pytest.raises(ValueError, match="k conflicts with this wall model"):
        Wall(mu=0.4, e_w=0.9, law="wu", method=model)


def test_floats_and_arrays_share_one_compiled_solve():
    # a wall's mu given as a Python float or as an array (and a new value) is the same
    # configuration: counted with JAX's compile events, whatever ran before in the process
    # (the first call compiles the solve unless an earlier test compiled it; the others never)
    flow = CouetteFlow(wall_speed=1.3, gap=0.02, alpha_mean=0.3)
    with count_compilations() as first:
        a = solve_couette(flow, MAT, Wall(mu=0.3, e_w=0.9), n_cells=18)
    with count_compilations() as later:
        b = solve_couette(flow, MAT, Wall(mu=jnp.asarray(0.3), e_w=jnp.asarray(0.9)), n_cells=18)
        other = solve_couette(flow, MAT, Wall(mu=np.float64(0.35), e_w=0.9), n_cells=18)
    assert later.count == 0, later.count
    assert first.count <= 1, first.count  # the solve is one program
    np.testing.assert_array_equal(a.theta, b.theta)
    assert bool(other.converged) and float(other.slip[0]) != float(a.slip[0])


def test_eager_derivatives_match_central_differences():
    # top-level jax.grad and jax.jvp (the compiled programs, each linearised only in the
    # arguments that move: here the material and the wall, then the flow) against
    # fourth-order central differences
    def slip(p, speed=1.3):
        flow = CouetteFlow(wall_speed=speed, gap=0.02, alpha_mean=0.3)
        mat = Material(e=p[1], d_p=1e-3, rho_p=2500.0)
        return solve_couette(flow, mat, Wall(mu=p[0], e_w=0.9), n_cells=18).slip[0]

    def fd(f, x, h):
        return (8 * (f(x + h) - f(x - h)) - (f(x + 2 * h) - f(x - 2 * h))) / (12 * h)

    p0 = np.array([0.3, 0.9])
    grad = np.asarray(jax.grad(slip)(jnp.asarray(p0)))
    for j in range(2):
        e = np.eye(2)[j]
        ref = fd(lambda x, e=e: float(slip(jnp.asarray(p0 + x * e))), 0.0, 1e-3 * p0[j])
        np.testing.assert_allclose(grad[j], ref, rtol=1e-6)
    _, tangent = jax.jvp(lambda v: slip(jnp.asarray(p0), v), (1.3,), (1.0,))
    ref = fd(lambda v: float(slip(jnp.asarray(p0), v)), 1.3, 1e-3)
    np.testing.assert_allclose(tangent, ref, rtol=1e-6)
