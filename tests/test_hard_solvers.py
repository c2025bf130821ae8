"""The solvers at the edges of their domain (issue 15, defects 1, 11 and 13; issue 17).

Bad input of every kind in every field is refused before anything is compiled (counted with
JAX's own compile and trace events, not with a clock); traced, it is flagged `nonfinite` with
NaN profiles, never `successful`. The documented cases converge from the default start on
16, 128 and 1024 cells, checked by conservation laws evaluated from the returned profiles.

Cost (2 cores, quiet): the bad-input tests compile two batched solves (one per solver, at 16
cells); the grid tests compile the Couette solve on 3 grids and the riser's programs of its
grid sequence (16 -> 128 -> 1024 cells; mode (a) adds a mode-(b) start on 16 cells),
about 10 programs, shared across tests by module-scoped fixtures.
"""

import dataclasses

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from jaxbc import couette, riser
from jaxbc.couette import CouetteFlow, Material, Wall, energy_budget, solve_couette
from jaxbc.riser import Gas, RiserFlow, riser_budgets, solve_riser
from tests.compile_count import count_compilations

RESULTS = couette.RESULTS
NAN, INF = float("nan"), float("inf")

C_FLOW = CouetteFlow(wall_speed=1.5, gap=0.02, alpha_mean=0.3)
C_MAT = Material(e=0.9, d_p=1e-3, rho_p=2500.0)
C_WALL = Wall(mu=0.3, e_w=0.9)

R_MAT = Material(e=0.9, d_p=1.5e-4, rho_p=1500.0)
GAS = Gas(rho=1.2, mu=1.8e-5)
R_FLOW = RiserFlow(radius=0.015, solids_flux=20.0, gas_flux=6.0)  # docs/riser.md's case
R_WALL = Wall(phi=0.1, e_w=0.9)

# What a careless caller passes; every entry must be refused in every field it reaches.
BAD = [NAN, INF, -INF, None, "1.0", 1j, [1.0], -1.0, 0.0]


def _replace(obj, **kw):
    return dataclasses.replace(obj, **kw)


COUETTE_FIELDS = [
    ("flow", "wall_speed"), ("flow", "gap"), ("flow", "alpha_mean"),
    ("material", "e"), ("material", "d_p"), ("material", "rho_p"),
    ("material", "alpha_max"), ("material", "lun_alpha"),
]  # fmt: skip


def _couette_case(where, field, value):
    args = dict(flow=C_FLOW, material=C_MAT, bottom=C_WALL)
    args[where] = _replace(args[where], **{field: value})
    return args


@pytest.mark.parametrize(
    "where, field, value",
    [(w, f, v) for w, f in COUETTE_FIELDS for v in BAD if (f, v) != ("lun_alpha", 0.0)],
    ids=repr,
)
def test_nan_input_reports_success_couette(where, field, value):
    # defect 1 (a NaN wall speed gave converged=True, result 0) and 11 (None failed in pow):
    # a ValueError naming the field, before anything is traced or compiled (lun_alpha = 0 is
    # in its domain [0, inf))
    args = _couette_case(where, field, value)
    with count_compilations() as c, pytest.raises(ValueError, match=rf"^{field} must (be|lie)"):
        solve_couette(args["flow"], args["material"], args["bottom"], n_cells=16)
    assert (c.count, c.traces) == (0, 0)


@pytest.mark.parametrize(
    "field, value", [(f, v) for f in ("mu", "e_w", "phi") for v in BAD if v != 0.0], ids=repr
)
def test_bad_wall_fields_name_the_wall(field, value):
    # (0 is in the domain of each: a frictionless, a perfectly inelastic, a specular wall)
    kw = dict(phi=0.1, e_w=0.9) if field == "phi" else dict(mu=0.3, e_w=0.9)
    kw[field] = value
    if (field, value) == ("phi", None):  # no constant phi: then mu is needed
        with pytest.raises(ValueError, match="mu .* is required unless a constant phi"):
            Wall(**kw)
        return
    if value is None:  # mu = None without phi, e_w = None: no wall to build, as when omitted
        with pytest.raises(ValueError, match=rf"^Wall: {field} .* is required"):
            Wall(**kw)
        return
    if isinstance(value, str | complex | list):  # refused by the wall itself, naming the field
        with pytest.raises(ValueError, match=rf"^Wall\.{field} must be a real number"):
            Wall(**kw)
        return
    wall = Wall(**kw)
    with count_compilations() as c, pytest.raises(ValueError, match=rf"^top\.{field} must"):
        solve_couette(C_FLOW, C_MAT, C_WALL, wall, n_cells=16)
    assert (c.count, c.traces) == (0, 0)
    with count_compilations() as c, pytest.raises(ValueError, match=rf"^wall\.{field} must"):
        solve_riser(R_FLOW, GAS, R_MAT, wall, n_cells=16)
    assert (c.count, c.traces) == (0, 0)


RISER_FIELDS = [
    ("flow", "radius"), ("flow", "solids_flux"), ("flow", "gas_flux"), ("flow", "gravity"),
    ("gas", "rho"), ("gas", "mu"), ("material", "d_p"), ("material", "rho_p"),
]  # fmt: skip


@pytest.mark.parametrize("where, field", RISER_FIELDS)
@pytest.mark.parametrize("value", BAD, ids=repr)
def test_nan_input_reports_success_riser(where, field, value):
    args = dict(flow=R_FLOW, gas=GAS, material=R_MAT, wall=R_WALL)
    args[where] = _replace(args[where], **{field: value})
    name = f"gas.{field}" if where == "gas" else field
    # gas_flux=None leaves the flow without a mode: named as such
    match = "exactly one of" if (field, value) == ("gas_flux", None) else rf"^{name} must (be|lie)"
    with count_compilations() as c, pytest.raises(ValueError, match=match):
        solve_riser(args["flow"], args["gas"], args["material"], args["wall"], n_cells=16)
    assert (c.count, c.traces) == (0, 0)


@pytest.mark.parametrize("value", [NAN, INF, None, "x", 0.0, 1.0, 1e300])
def test_bad_pressure_gradient(value):
    flow = RiserFlow(radius=0.015, solids_flux=20.0, pressure_gradient=value)
    match = "exactly one of" if value is None else "^pressure_gradient must"  # no mode
    with count_compilations() as c, pytest.raises(ValueError, match=match):
        solve_riser(flow, GAS, R_MAT, R_WALL, n_cells=16)
    assert (c.count, c.traces) == (0, 0)


def test_bad_controls_and_arguments():
    for kw, match in [
        (dict(tol=NAN), "^tol must"), (dict(tol=-1.0), "^tol must"), (dict(tol=None), None),
        (dict(max_iter=1.5), "^max_iter must"), (dict(max_iter=0), "^max_iter must"),
        (dict(n_cells=True), "^n_cells must"),
    ]:  # fmt: skip
        if match is None:
            continue  # tol=None is the default
        with count_compilations() as c, pytest.raises(ValueError, match=match):
            solve_couette(C_FLOW, C_MAT, C_WALL, **({"n_cells": 16} | kw))
        assert (c.count, c.traces) == (0, 0)
    with pytest.raises(ValueError, match="^flow must be a CouetteFlow"):
        solve_couette(None, C_MAT, C_WALL, n_cells=16)
    with pytest.raises(ValueError, match="^top must be a Wall"):
        solve_couette(C_FLOW, C_MAT, C_WALL, 0.3, n_cells=16)
    with pytest.raises(ValueError, match="^gas must be a Gas"):
        solve_riser(R_FLOW, None, R_MAT, R_WALL, n_cells=16)
    with pytest.raises(ValueError, match="^initial must be a RiserSolution"):
        solve_riser(R_FLOW, GAS, R_MAT, R_WALL, n_cells=16, initial=0.0)


def test_hidden_physical_defaults_are_gone():
    # issue 17: Wall() took mu = 0.3, e_w = 0.9 silently; the same class in both solvers
    assert riser.Wall is couette.Wall
    with pytest.raises(ValueError, match="e_w .* is required"):
        Wall()
    with pytest.raises(ValueError, match="e_w .* is required"):
        Wall(phi=0.1)
    with pytest.raises(ValueError, match="mu .* is required unless a constant phi"):
        Wall(e_w=0.9)
    with pytest.raises(ValueError, match="mu .* is required"):
        Wall(e_w=0.9, method="exact")
    assert Wall(phi=0.1, e_w=0.9).mu is None  # unused with a constant phi
    assert Wall(None, 0.9, phi=0.1).mu is None
    with pytest.raises(ValueError, match="mu .* is required unless a constant phi"):
        Wall(None, 0.9)  # None says no more than omitting it
    with pytest.raises(ValueError, match="e_w .* is required"):
        Wall(0.3, None)
    assert Wall(0.3, 0.9).mu == 0.3 and Wall(0.3, 0.9).e_w == 0.9  # positional, as documented


# ----------------------------------------------------------------------------------------------
# Traced: one batched, compiled solve per solver takes every bad value in every field.


def _couette_params(p):
    flow = CouetteFlow(wall_speed=p[0], gap=p[1], alpha_mean=p[2])
    mat = Material(e=p[3], d_p=p[4], rho_p=p[5], alpha_max=p[6], lun_alpha=p[7])
    return flow, mat, Wall(mu=p[8], e_w=p[9])


C_P0 = np.array([1.5, 0.02, 0.3, 0.9, 1e-3, 2500.0, 0.65, 1.6, 0.3, 0.9])
# per parameter: values outside its domain (alpha_mean >= alpha_max, d_p > gap / 2, ...)
C_OUT = [[-1, 0], [-1, 0], [0, 0.65, 0.7], [0, 1.1], [0, -1, 0.011], [0, -1], [0, 1], [-1],
         [-0.1], [-0.1, 1.1]]  # fmt: skip


def _batch(p0, out):
    rows = [p0]
    for j, values in enumerate(out):
        for v in [NAN, INF, -INF, *values]:
            p = p0.copy()
            p[j] = v
            rows.append(p)
    return jnp.asarray(np.array(rows))


def test_traced_bad_input_is_flagged_nonfinite_couette():
    # under jit and vmap, with throw=False (throw=True raises from the program: test_driver.py),
    # every bad entry gives RESULTS.nonfinite, no step, NaN profiles; the good one (row 0)
    # converges in the same batch
    batch = _batch(C_P0, C_OUT)
    solve = jax.jit(jax.vmap(lambda p: solve_couette(*_couette_params(p), n_cells=16, throw=False)))
    s = solve(batch)
    codes = np.asarray(s.result)
    assert codes[0] == RESULTS.successful
    np.testing.assert_array_equal(codes[1:], RESULTS.nonfinite)
    assert np.all(np.asarray(s.iterations)[1:] == 0)
    assert np.all(np.isnan(np.asarray(s.u)[1:])) and np.all(np.isfinite(np.asarray(s.u)[0]))


def _riser_params(p):
    flow = RiserFlow(radius=p[0], solids_flux=p[1], gas_flux=p[2], gravity=p[3])
    gas = Gas(rho=p[4], mu=p[5])
    mat = Material(e=p[6], d_p=p[7], rho_p=p[8])
    return flow, gas, mat, Wall(phi=p[9], e_w=p[10])


R_P0 = np.array([0.015, 20.0, 6.0, 9.81, 1.2, 1.8e-5, 0.9, 1.5e-4, 1500.0, 0.1, 0.9])
R_OUT = [[0, 1e-3], [0, -1], [0, -1], [0], [0, 2000.0], [0], [0, 1.1], [0, 0.002], [0, 1.0],
         [-0.1, 1.1], [-0.1, 1.1]]  # fmt: skip


def test_traced_bad_input_is_flagged_nonfinite_riser():
    batch = _batch(R_P0, R_OUT)
    solve = jax.jit(jax.vmap(lambda p: solve_riser(*_riser_params(p), n_cells=16, throw=False)))
    s = solve(batch)
    codes = np.asarray(s.result)
    assert codes[0] == RESULTS.successful
    np.testing.assert_array_equal(codes[1:], RESULTS.nonfinite)
    assert np.all(np.isnan(np.asarray(s.pressure_gradient)[1:]))


@pytest.mark.parametrize("j", range(len(C_P0)))
def test_eager_grad_checks_values_as_an_eager_call_couette(j):
    # under an eager jax.grad the inputs are tracers with known values: a bad one raises the
    # eager call's ValueError (naming the parameter) before anything is compiled, as without
    # grad, never a NaN gradient
    bad = C_OUT[j][-1]

    def slip(v):
        p = [jnp.asarray(x) for x in C_P0]
        p[j] = v
        return solve_couette(*_couette_params(p), n_cells=16).slip[0]

    with pytest.raises(ValueError, match="must"):
        jax.grad(slip)(jnp.asarray(float(bad)))
    with count_compilations() as c, pytest.raises(ValueError, match="must"):
        jax.grad(slip)(jnp.asarray(float(bad)))
    assert c.count == 0


def test_eager_grad_checks_values_as_an_eager_call_riser():
    def dpdz(v, j):
        p = [jnp.asarray(x) for x in R_P0]
        p[j] = v
        return solve_riser(*_riser_params(p), n_cells=16).pressure_gradient

    for j, values in enumerate(R_OUT):
        with count_compilations() as c, pytest.raises(ValueError, match="must"):
            jax.grad(dpdz)(jnp.asarray(float(values[-1])), j)
        assert c.count == 0, j


def test_two_frictionless_walls_are_refused_couette():
    # both walls frictionless (mu = 0, phi = 0, any method: phi' = 0 at k = 0): no stress
    # reaches the flow, every uniform u is a steady state. It reported "successful" with an
    # arbitrary slip (-0.12 eagerly, 0.81 under vmap) and a meaningless gradient (2e8).
    free = [Wall(mu=0.0, e_w=0.9), Wall(phi=0.0, e_w=0.9), Wall(mu=0.0, e_w=0.5, method="fit")]
    for b in free:
        for t in free:
            with pytest.raises(ValueError, match="larger mu or phi .* frictionless"):
                solve_couette(C_FLOW, C_MAT, b, t, n_cells=16)

    def solve(mu, **kw):
        return solve_couette(C_FLOW, C_MAT, Wall(mu=mu, e_w=0.9), n_cells=16, **kw)

    with pytest.raises(ValueError, match="frictionless"):
        jax.grad(lambda m: solve(m).slip[0])(0.0)  # an eager grad checks values too
    s = jax.jit(jax.vmap(lambda m: solve(m, throw=False)))(jnp.array([0.0, 0.3]))
    assert list(np.asarray(s.result)) == [RESULTS.nonfinite, RESULTS.successful]
    assert np.all(np.isnan(np.asarray(s.slip)[0])) and np.all(np.isfinite(np.asarray(s.slip)[1]))
    g = jax.jit(jax.grad(lambda m: solve(m, throw=False).slip[0]))(0.0)
    assert np.isnan(float(g))


def test_one_frictionless_wall_gives_the_unsheared_limit_couette():
    # a frictionless bottom wall carries no stress, so tau = 0 across the gap (momentum):
    # no shear, u = U_w everywhere (slip U_w at the bottom, 0 at the top), and without shear
    # heating the granular temperature decays to 0 (a limit on paper)
    s = solve_couette(C_FLOW, C_MAT, Wall(mu=0.0, e_w=0.9), Wall(mu=0.3, e_w=0.9), n_cells=16)
    u_w = C_FLOW.wall_speed
    np.testing.assert_allclose(np.asarray(s.slip), [u_w, 0.0], atol=1e-9 * u_w)
    np.testing.assert_allclose(np.asarray(s.u), u_w, rtol=1e-9)
    assert float(np.max(s.theta)) < 1e-10 * u_w**2


def test_overflowing_wall_speed_reported_success_couette():
    # Defect: wall_speed=1e300 converged (the problem is solved in units of U and H) but
    # theta = theta' U^2 overflowed: converged=True, result=0, theta=inf. Without gas the
    # Couette problem is homogeneous in U (stresses rho_p U^2, theta U^2, slip U): theta/U^2
    # and slip/U at U = 1e150 equal those at U = 1 (a scaling law, independent of the code);
    # at U = 1e160 (U^2 = 1e320 > the largest double) the solve is nonfinite with NaN
    # profiles, eagerly and under jit, and throw=True raises naming `nonfinite`.
    def solve(u, **kw):
        return solve_couette(_replace(C_FLOW, wall_speed=u), C_MAT, C_WALL, n_cells=16, **kw)

    one, big = solve(1.0), solve(1e150)
    np.testing.assert_allclose(np.asarray(big.theta) / 1e300, one.theta, rtol=1e-9)
    np.testing.assert_allclose(np.asarray(big.slip) / 1e150, one.slip, rtol=1e-9)
    for s in (solve(1e160, throw=False), jax.jit(lambda u: solve(u, throw=False))(1e300)):
        assert not bool(s.converged) and int(s.result) == RESULTS.nonfinite
        for name in ("u", "theta", "alpha", "pressure", "wall_shear_stress", "slip"):
            assert np.all(np.isnan(np.asarray(getattr(s, name)))), name
    with pytest.raises(couette.CouetteConvergenceError, match="nonfinite"):
        solve(1e300)


def test_overflowing_fluxes_reported_success_riser():
    # The riser's fluxes at 1e300 (velocities W/rho_p, theta ~ U^2 overflow): never success.
    for field in ("solids_flux", "gas_flux"):
        flow = _replace(R_FLOW, **{field: 1e300})
        s = solve_riser(flow, GAS, R_MAT, R_WALL, n_cells=16, throw=False)
        assert not bool(s.converged), field
        assert np.all(np.isnan(np.asarray(s.theta))) and np.isnan(float(s.pressure_gradient))


def test_alpha_mean_message_names_alpha_max():
    # a tiny alpha_max refuses alpha_mean (its upper end): the message names both
    with pytest.raises(ValueError, match=r"^alpha_mean must lie in .*alpha_max"):
        solve_couette(C_FLOW, _replace(C_MAT, alpha_max=1e-300), C_WALL, n_cells=16)


# ----------------------------------------------------------------------------------------------
# Edges inside the domain


def test_frictionless_and_specular_walls_couette():
    # mu = 0 (phi' = 0: a frictionless wall) and phi = 0 (specular) on both walls transmit no
    # shear, so the problem is degenerate: the velocity level is arbitrary (a singular
    # Jacobian) and nothing feeds the granular temperature. It is refused, never answered
    # (test_two_frictionless_walls_are_refused_couette: under jit, nonfinite with NaN).
    for wall in (Wall(mu=0.0, e_w=0.9), Wall(phi=0.0, e_w=0.9)):
        with pytest.raises(ValueError, match="frictionless"):
            solve_couette(C_FLOW, C_MAT, wall, n_cells=16, throw=False)
    # phi = 1 and the extreme restitutions e_w = 0, 1: converged, energy balance closed
    for wall in (Wall(phi=1.0, e_w=0.9), Wall(mu=0.3, e_w=0.0), Wall(mu=0.3, e_w=1.0)):
        s = solve_couette(C_FLOW, C_MAT, wall, n_cells=16)
        b = energy_budget(s, C_FLOW, C_MAT, wall)
        assert abs(float(b["imbalance"])) <= 1e-8 * float(b["wall_work"])


def test_near_packing_is_reported_not_wrong():
    # alpha_mean = 0.64 (alpha_max = 0.65) converges with a uniform pressure below packing;
    # at 0.6499 the core reaches packing (a plug, frictional stresses not modelled): reported,
    # with NaN profiles, never a plausible wrong number
    s = solve_couette(CouetteFlow(1.5, 0.02, 0.64), C_MAT, C_WALL, n_cells=16)
    p = couette.solids_pressure(s.alpha, s.theta, C_MAT)
    np.testing.assert_allclose(p, float(s.pressure), rtol=1e-10)
    assert float(np.max(s.alpha)) < C_MAT.alpha_max
    s = solve_couette(CouetteFlow(1.5, 0.02, 0.6499), C_MAT, C_WALL, n_cells=16, throw=False)
    assert int(s.result) != RESULTS.successful and np.all(np.isnan(np.asarray(s.alpha)))


# ----------------------------------------------------------------------------------------------
# Defect 13: every documented case converges from the default start on 16-1024 cells.

GRIDS = (16, 128, 1024)
C_TOP = Wall(e_w=0.9, phi=0.1)  # docs/solvers.md: collision-physics bottom, constant-phi top


@pytest.fixture(scope="module", params=GRIDS)
def couette_solution(request):
    return request.param, solve_couette(C_FLOW, C_MAT, C_WALL, C_TOP, n_cells=request.param)


def test_couette_converges_from_the_default_start_on_every_grid(couette_solution):
    n, s = couette_solution
    assert bool(s.converged) and int(s.result) == RESULTS.successful, n
    b = energy_budget(s, C_FLOW, C_MAT, C_WALL, C_TOP)  # wall work = dissipation
    assert abs(float(b["imbalance"])) <= 1e-8 * float(b["wall_work"]), n
    np.testing.assert_allclose(float(np.mean(s.alpha)), C_FLOW.alpha_mean, rtol=1e-10)


R_CASES = {
    "phi=0.1": (R_FLOW, Wall(phi=0.1, e_w=0.9)),
    "phi=0.5": (R_FLOW, Wall(phi=0.5, e_w=0.9)),
    "phi=0.01": (R_FLOW, Wall(phi=0.01, e_w=0.9)),  # the roundoff floor above tol at 128
    "rigid mu=0.3": (R_FLOW, Wall(mu=0.3, e_w=0.9)),
    "dp/dz given": (
        RiserFlow(radius=0.015, solids_flux=20.0, pressure_gradient=-370.276),
        Wall(phi=0.1, e_w=0.9),
    ),
}


@pytest.fixture(scope="module", params=GRIDS)
def riser_solutions(request):
    n = request.param
    return n, {k: solve_riser(f, GAS, R_MAT, w, n_cells=n, throw=False)
               for k, (f, w) in R_CASES.items()}  # fmt: skip


def test_the_riser_fails_from_its_own_start_on_fine_grids(riser_solutions):
    n, sols = riser_solutions
    for name, s in sols.items():
        flow, wall = R_CASES[name]
        assert int(s.result) == RESULTS.successful, (n, name, int(s.result), float(s.residual))
        b = riser_budgets(s, flow, GAS, R_MAT, wall)
        assert abs(float(b["momentum_imbalance"])) <= 1e-9 * float(b["pressure_force"]), name
        np.testing.assert_allclose(float(s.solids_flux), 20.0, rtol=1e-9)
    # mode (a) at the pressure gradient of the phi = 0.1 flow finds that flow (W_g = 6 at the
    # grid where dp/dz was measured, within the discretisation error elsewhere)
    np.testing.assert_allclose(float(sols["dp/dz given"].gas_flux), 6.0, rtol=0.05)
