"""The solver driver: a third scene added with nothing but its physics, errors and logging.

The scene is the block of docs/solvers.md ("Adding a scene"), run here as the docs show it:
steady heat conduction with a Bratu source, `-u'' = lambda exp(u)` on `(0, 1)`, Robin walls
`u'(0) = h (u(0) - u_inf)`, `-u'(1) = h (u(1) - u_inf)`, and the heating `lambda` the global
unknown that gives the mean temperature `u_mean`. Reference (independent of the code): the
closed form `u = ln(2 c^2 / lambda) - 2 ln cosh(c (x - 1/2))` (it solves the equation for any
`c`), with `c` from the wall condition and `lambda` from the mean, solved by mpmath
(`findroot`, `quad`) to 30 digits. Gradients against central finite differences of the
solves and against mpmath's derivative of the closed form.

Cost (2 cores): the scene's programs at 16, 32 and 64 cells (each a few hundred equations),
the Couette solve on 16 cells for the `throw` and logging checks.
"""

import logging
import re
from pathlib import Path

import jax
import jax.extend
import jax.numpy as jnp
import mpmath as mp
import numpy as np
import pytest

from jaxbc import couette, riser
from jaxbc._src.solvers import driver
from tests.compile_count import count_compilations

ROOT = Path(__file__).resolve().parents[1]
DOCS = (ROOT / "docs" / "solvers.md").read_text()
BLOCK = re.search(r"## Adding a scene\n.*?```python\n(.*?)```", DOCS, re.S).group(1)

H, U_INF, U_MEAN = 2.0, 0.0, 0.5
RESULTS = driver.RESULTS


@pytest.fixture(scope="module")
def scene():
    ns: dict = {}
    exec(compile(BLOCK, "docs/solvers.md", "exec"), ns)  # noqa: S102
    return ns


def _closed_form(h, u_inf=U_INF, u_mean=U_MEAN, dps=30):
    """`(c, lambda, u(x))` of the continuous problem, by mpmath."""
    with mp.workdps(dps):
        h, u_inf, u_mean = mp.mpf(h), mp.mpf(u_inf), mp.mpf(u_mean)
        lncosh = lambda c: mp.quad(lambda x: mp.log(mp.cosh(c * (x - 0.5))), [0, 1])  # noqa: E731

        def wall(c):  # u'(0) = 2 c tanh(c/2) = h (u(0) - u_inf), ln(2c^2/lam) = u_mean + 2 I(c)
            return 2 * c * mp.tanh(c / 2) - h * (
                u_mean + 2 * lncosh(c) - 2 * mp.log(mp.cosh(c / 2)) - u_inf
            )

        c = mp.findroot(wall, 1.0)
        top = u_mean + 2 * lncosh(c)
        lam = 2 * c**2 * mp.exp(-top)
        return c, lam, lambda x: top - 2 * mp.log(mp.cosh(c * (x - 0.5)))


def test_docs_example_runs_and_matches_the_closed_form(scene):
    sol = scene["sol"]
    assert isinstance(sol, driver.Solution) and bool(sol.converged)
    assert int(sol.result) == RESULTS.successful
    c, lam, u = _closed_form(H)
    assert float(lam) == pytest.approx(0.902605115335466, rel=1e-12)  # the value the docs state
    # 64 cells, second order: lambda and the profile to a few 1e-5
    assert float(sol.source) == pytest.approx(float(lam), rel=1e-4)
    ref = np.array([float(u(x)) for x in np.asarray(sol.x)])
    np.testing.assert_allclose(sol.u, ref, atol=1e-4)
    np.testing.assert_allclose(sol.u_wall, [float(u(0)), float(u(1))], atol=1e-4)
    # the discrete mean temperature is the one given, to the tolerance
    assert float(jnp.mean(sol.u)) == pytest.approx(U_MEAN, abs=1e-12)


def test_second_order_grid_convergence(scene):
    _, lam, _ = _closed_form(H)
    solve, wall = scene["solve_heating"], scene["RobinWall"]
    err = [
        abs(float(solve(wall(H, U_INF), U_MEAN, n_cells=n).source) - float(lam)) for n in (16, 32)
    ]
    assert 3.5 < err[0] / err[1] < 4.5  # order 2 (the wall gradients and fluxes)


def test_gradient_in_the_wall_parameter(scene):
    solve, wall = scene["solve_heating"], scene["RobinWall"]
    source = lambda h: solve(wall(h, U_INF), U_MEAN).source  # noqa: E731
    g = float(jax.grad(source)(H))
    assert g == pytest.approx(float(scene["dlam_dh"]), rel=1e-14)  # the docs' gradient
    d = 1e-4
    fd = (float(source(H + d)) - float(source(H - d))) / (2 * d)  # of the discrete solves
    assert g == pytest.approx(fd, rel=1e-7)
    # of the continuous problem: a central difference of the closed form at 40 digits (an
    # explicit step: mp.diff's own follows the global precision, which other tests raise)
    step = mp.mpf("1e-12")
    with mp.workdps(40):
        lam = lambda h: _closed_form(h, dps=40)[1]  # noqa: E731
        exact = (lam(mp.mpf(H) + step) - lam(mp.mpf(H) - step)) / (2 * step)
    assert g == pytest.approx(float(exact), rel=1e-3)
    # and in u_inf: a warmer ambient needs less heating (d lambda / d u_inf < 0)
    gi = float(jax.grad(lambda t: solve(wall(H, t), U_MEAN).source)(U_INF))
    fdi = (float(solve(wall(H, d), U_MEAN).source) - float(solve(wall(H, -d), U_MEAN).source)) / (
        2 * d
    )
    assert gi < 0 and gi == pytest.approx(fdi, rel=1e-7)


def test_jit_and_vmap_agree_with_eager_solves(scene):
    solve, wall = scene["solve_heating"], scene["RobinWall"]
    hs = jnp.array([0.5, 2.0, 10.0])
    batched = jax.jit(jax.vmap(lambda h: solve(wall(h, U_INF), U_MEAN).source))(hs)
    eager = [float(solve(wall(float(h), U_INF), U_MEAN).source) for h in hs]
    np.testing.assert_allclose(batched, eager, rtol=1e-12)
    for h, lam in zip(hs, batched, strict=True):
        assert float(lam) == pytest.approx(float(_closed_form(float(h))[1]), rel=1e-3)
    # a gradient under jit and vmap, against the eager one
    gs = jax.jit(jax.vmap(jax.grad(lambda h: solve(wall(h, U_INF), U_MEAN).source)))(hs)
    assert float(gs[1]) == pytest.approx(float(scene["dlam_dh"]), rel=1e-10)


def test_second_derivatives_are_those_of_the_implicit_function(scene):
    # jax.hessian of a solve differentiates its derivative rule: the root and the Jacobian's
    # factors must move with the parameters there (they did not: the Couette solve's
    # d2 slip / d mu2 was 1.72 where central differences of its gradient give 5.08)
    solve, wall = scene["solve_heating"], scene["RobinWall"]

    def source(p):
        return solve(wall(p[0], p[1]), U_MEAN, n_cells=16).source

    p0 = jnp.array([H, 0.1])
    hess = np.asarray(jax.hessian(source)(p0))
    assert hess[0, 1] == pytest.approx(hess[1, 0], rel=1e-10)  # symmetric
    d = 1e-4
    grad = jax.grad(source)
    for j in range(2):  # central differences of the implicit gradient, the level below
        e = np.eye(2)[j] * d
        fd = (np.asarray(grad(p0 + e)) - np.asarray(grad(p0 - e))) / (2 * d)
        np.testing.assert_allclose(hess[:, j], fd, rtol=2e-6, atol=1e-10)
    # of the continuous problem: d2 lambda / d h2 by mpmath's central difference of the
    # closed form (40 digits), to the discretisation error of 16 cells
    step = mp.mpf("1e-8")
    with mp.workdps(40):
        lam = lambda h: _closed_form(h, u_inf=mp.mpf("0.1"), dps=40)[1]  # noqa: E731
        h0 = mp.mpf(H)
        exact = (lam(h0 + step) - 2 * lam(h0) + lam(h0 - step)) / step**2
    assert hess[0, 0] == pytest.approx(float(exact), rel=2e-2)
    # under jit and vmap, the same numbers
    batched = jax.jit(jax.vmap(jax.hessian(source)))(jnp.stack([p0, p0]))
    np.testing.assert_allclose(batched[1], hess, rtol=1e-10)


def test_one_compiled_solve_per_grid(scene):
    solve, wall = scene["solve_heating"], scene["RobinWall"]
    solve(wall(1.0, 0.0), 0.3, n_cells=64)  # compiled by the docs block already, or now
    arrays = wall(jnp.asarray(3.0), jnp.asarray(0.1)), jnp.asarray(0.2)
    with count_compilations() as c:
        s = solve(wall(3.0, 0.1), 0.2, n_cells=64)  # other values, Python floats: no compile
        s2 = solve(*arrays, n_cells=64)  # arrays: the same program
    assert c.count == 0
    assert float(s.source) == float(s2.source)


def test_bad_input(scene):
    solve, wall = scene["solve_heating"], scene["RobinWall"]
    for bad in (-1.0, 0.0, float("nan"), float("inf"), None, "1"):
        with pytest.raises(ValueError, match="h"):
            solve(wall(bad, 0.0), U_MEAN)
    with pytest.raises(ValueError, match="u_mean"):
        solve(wall(H, 0.0), float("nan"))
    with pytest.raises(ValueError, match="max_iter"):
        solve(wall(H, 0.0), U_MEAN, max_iter=0)
    # traced, a bad input starts Newton at NaN: nonfinite, no step, NaN fields, finite grid
    s = jax.jit(lambda h: solve(wall(h, 0.0), U_MEAN, throw=False))(-1.0)
    assert int(s.result) == RESULTS.nonfinite and int(s.iterations) == 0
    assert not bool(s.converged) and np.all(np.isnan(np.asarray(s.u)))
    assert np.isnan(float(s.source)) and np.all(np.isfinite(np.asarray(s.x)))


def test_non_convergence_raises_the_error_class(scene):
    solve, w = scene["solve_heating"], scene["RobinWall"](H, U_INF)
    s = solve(w, U_MEAN, max_iter=1, throw=False)
    assert int(s.result) == RESULTS.max_steps_reached and int(s.iterations) == 1
    assert not bool(s.converged) and np.all(np.isnan(np.asarray(s.u)))
    with pytest.raises(
        driver.ConvergenceError, match="heating solve did not converge: max_steps_reached"
    ) as info:
        solve(w, U_MEAN, max_iter=1)
    assert info.value.result == RESULTS.max_steps_reached
    assert int(info.value.solution.result) == RESULTS.max_steps_reached
    assert info.value.scene == "heating"  # the one error class names the scene


def test_throw_raises_under_jit_and_vmap(scene):
    solve, wall = scene["solve_heating"], scene["RobinWall"]
    text = r"max_steps_reached.*Pass throw=False"
    f = jax.jit(lambda it: solve(wall(H, U_INF), U_MEAN, max_iter=it).source)
    assert float(f(40)) == pytest.approx(float(scene["sol"].source), rel=1e-14)  # converged: fine
    with pytest.raises(Exception, match=text):
        jax.block_until_ready(f(1))
    v = jax.jit(jax.vmap(lambda h: solve(wall(h, U_INF), U_MEAN, max_iter=3).source))
    with pytest.raises(Exception, match=text):  # one of the batch fails: the call raises
        jax.block_until_ready(v(jnp.array([1e-3, 2.0])))
    # eager vmap and eager grad are traced too: the same check raises the error class itself
    with pytest.raises(driver.ConvergenceError, match="max_steps_reached"):
        jax.vmap(lambda h: solve(wall(h, U_INF), U_MEAN, max_iter=1).source)(jnp.array([2.0]))
    with pytest.raises(driver.ConvergenceError, match="max_steps_reached"):
        jax.grad(lambda h: solve(wall(h, U_INF), U_MEAN, max_iter=1).source)(H)
    # throw=False under jit: the flagged solution
    s = jax.jit(lambda it: solve(wall(H, U_INF), U_MEAN, max_iter=it, throw=False))(1)
    assert int(s.result) == RESULTS.max_steps_reached and np.isnan(float(s.source))
    # and a converged gradient under jit with throw=True is that with throw=False
    g = [
        jax.jit(jax.grad(lambda h, t=t: solve(wall(h, U_INF), U_MEAN, throw=t).source))(H)
        for t in (True, False)
    ]
    assert float(g[0]) == float(g[1]) == pytest.approx(float(scene["dlam_dh"]), rel=1e-12)


def test_retry_hook_solves_once_more_from_the_scenes_second_start(scene):
    # a scene whose start is shifted by an input: at +1e3, exp(u) overflows (nonfinite at
    # the first pass); its retry hook restarts from the unshifted start. Eagerly the driver
    # takes it once; under jit the outcome is traced and nothing is retried (reported).
    heating, robin = scene["Heating"], scene["RobinWall"]
    calls = []

    class Shifted(heating):
        name = "heating-shifted"

        def __init__(self, inputs, n_cells):
            driver.Problem.__init__(self, inputs, n_cells)
            self.wall, self.u_mean, self.shift = inputs

        @classmethod
        def check(cls, inputs, n_cells, tol, max_iter):
            return heating.check(inputs[:2], n_cells, tol, max_iter)

        @classmethod
        def retry(cls, inputs, n_cells, max_iter):
            calls.append(n_cells)
            return (*inputs[:2], 0.0 * inputs[2])

        def initial(self):
            x, log_lam = super().initial()
            return x + self.shift, log_lam

    def run(shift, throw=True):
        return driver.solve(Shifted, (robin(H, U_INF), U_MEAN, shift), n_cells=64, throw=throw)

    sol = run(1e3)
    _, lam, _ = _closed_form(H)
    assert bool(sol.converged) and calls == [64]
    assert float(sol.source) == pytest.approx(float(lam), rel=1e-4)  # as the docs' scene
    s = jax.jit(lambda t: run(t, throw=False))(1e3)
    assert int(s.result) == RESULTS.nonfinite and calls == [64]
    assert bool(run(0.0).converged) and calls == [64]  # a converged solve: no retry


def _equations(jaxpr) -> int:
    n = 0
    for e in jaxpr.eqns:
        n += 1
        for p in e.params.values():
            for sub in p if isinstance(p, (tuple, list)) else (p,):
                if isinstance(sub, jax.extend.core.ClosedJaxpr):
                    n += _equations(sub.jaxpr)
                elif isinstance(sub, jax.extend.core.Jaxpr):
                    n += _equations(sub)
    return n


def test_the_runtime_check_adds_a_few_equations(scene):
    solve, wall = scene["solve_heating"], scene["RobinWall"]
    counts = []
    for throw in (True, False):
        f = lambda h, t=throw: solve(wall(h, U_INF), U_MEAN, throw=t).source
        counts.append(_equations(jax.make_jaxpr(f)(H).jaxpr))
    assert 0 < counts[0] - counts[1] <= 8  # one callback and its operands, whatever the scene


def test_the_scenes_share_the_error_class_and_the_codes():
    assert couette.ConvergenceError is riser.ConvergenceError is driver.ConvergenceError
    assert issubclass(couette.CouetteConvergenceError, driver.ConvergenceError)
    assert issubclass(riser.RiserConvergenceError, driver.ConvergenceError)
    assert issubclass(couette.CouetteSolution, driver.Solution)
    assert issubclass(riser.RiserSolution, driver.Solution)
    assert couette.RESULTS is riser.RESULTS is driver.RESULTS
    assert (
        RESULTS.max_steps_reached.message == "the iteration limit was reached before the tolerance"
    )
    assert driver.result_message(RESULTS.nonfinite).startswith(
        "nonfinite (the residual is not finite"
    )


def test_couette_throw_under_jit_names_the_code_and_compile_notes_are_logged(caplog, capfd):
    flow, mat = couette.CouetteFlow(), couette.Material()
    wall = couette.Wall(e_w=0.9, phi=0.2)
    with caplog.at_level(logging.INFO, logger="jaxbc"):
        s = couette.solve_couette(flow, mat, wall, n_cells=12)  # a new grid: compiles, logs
    assert bool(s.converged)
    notes = [r for r in caplog.records if r.name == "jaxbc.solvers"]
    assert notes and "compiling the solver for n_cells=12" in notes[0].getMessage()
    assert "compiling" not in capfd.readouterr().err  # nothing printed: logging only
    with pytest.raises(
        Exception, match=r"Couette solve did not converge: max_steps_reached.*throw=False"
    ):
        jax.block_until_ready(
            jax.jit(lambda it: couette.solve_couette(flow, mat, wall, n_cells=12, max_iter=it).u)(1)
        )


def test_compile_notes_are_silent_by_default(tmp_path):
    import subprocess
    import sys

    code = (
        "import jax; jax.config.update('jax_enable_x64', True)\n"
        "from jaxbc import couette\n"
        "s = couette.solve_couette(couette.CouetteFlow(), couette.Material(),"
        " couette.Wall(e_w=0.9, phi=0.2), n_cells=8)\n"
        "assert bool(s.converged)\n"
    )
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT)
    assert res.returncode == 0, res.stderr
    assert "compiling" not in res.stderr
    configured = "import logging; logging.basicConfig(level=logging.INFO)\n" + code
    shown = subprocess.run(
        [sys.executable, "-c", configured], capture_output=True, text=True, cwd=ROOT
    )
    assert shown.returncode == 0, shown.stderr
    assert "jaxbc.couette: compiling the solver for n_cells=8" in shown.stderr


def test_problem_is_an_abstract_base():
    # issue 27: a scene missing a required method was instantiable and failed inside a solve
    from jaxbc._src.solvers.driver import Problem

    class NoResidual(Problem):
        @classmethod
        def check(cls, inputs, n_cells, tol, max_iter):
            return True

        def initial(self):
            return 0.0

        def linear_solver(self):
            return None

        def outputs(self, x):
            return {}

    with pytest.raises(TypeError, match="residual"):
        NoResidual((), 8)
