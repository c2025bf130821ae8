"""Globalised Newton with implicit derivatives, on generic problems with known roots.

The discretised Bratu problem against its analytic solution (second-order convergence), a
pytree system with a closed-form root and closed-form derivatives, derivatives through
``custom_root`` against finite differences, and every result code; the loop against a NumPy
reference of its globalisation (one residual evaluation per trial point, a Jacobian per
accepted point only), and both solvers' reverse-mode derivatives against forward mode and
central differences.
"""

import math

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from jax.flatten_util import ravel_pytree

from jaxbc._src.solvers.newton import RESULTS, newton_solve, result_message


class DenseSolver:
    """``(J - sigma |diag J|) dx = rhs`` by a dense LU, for unknowns shaped like ``x0``.

    It holds no arrays of ``x0`` (that may be traced): only its structure.
    """

    def __init__(self, x0):
        flat, self.unravel = ravel_pytree(x0)
        self.eye = np.eye(flat.shape[0])

    def assemble(self, lin):
        def column(e):  # J e_j
            return ravel_pytree(lin(self.unravel(e)))[0]

        return jax.vmap(column)(jnp.asarray(self.eye, jnp.float64)).T

    def factor(self, jac, sigma):
        return jax.scipy.linalg.lu_factor(jac - sigma * jnp.diag(jnp.abs(jnp.diag(jac))))

    def substitute(self, factors, rhs):
        return self.unravel(jax.scipy.linalg.lu_solve(factors, ravel_pytree(rhs)[0]))


def bratu_residual(u, lam):
    """``u'' + lam exp(u) = 0`` on (0, 1), ``u = 0`` at both ends; interior nodes."""
    h = 1.0 / (u.shape[0] + 1)
    up = jnp.concatenate([jnp.zeros(1), u, jnp.zeros(1)])
    return (up[:-2] - 2.0 * up[1:-1] + up[2:]) / h**2 + lam * jnp.exp(u)


def bratu_exact(x, lam):
    """``-2 log(cosh((x - 1/2) t/2) / cosh(t/4))``, ``t = sqrt(2 lam) cosh(t/4)`` (lower branch)."""
    t = 1.0
    for _ in range(50):  # Newton on g(t) = t - sqrt(2 lam) cosh(t/4)
        a = math.sqrt(2.0 * lam)
        t -= (t - a * math.cosh(t / 4)) / (1.0 - a * math.sinh(t / 4) / 4)
    return -2.0 * np.log(np.cosh((x - 0.5) * t / 2) / math.cosh(t / 4))


def solve_bratu(lam, n, **kwargs):
    kwargs.setdefault("tol", 1e-10)
    u0 = jnp.zeros(n - 1)
    return newton_solve(lambda u: bratu_residual(u, lam), u0, DenseSolver(u0), **kwargs)


@jax.jit
def bratu_mid(lam):
    return solve_bratu(lam, 32).value[15]  # u(1/2)


def test_bratu_matches_analytic_solution_second_order():
    errors = []
    for n in (16, 32, 64):
        sol = solve_bratu(1.0, n)
        assert int(sol.result) == RESULTS.successful and float(sol.residual) <= 1e-10
        assert 2 <= int(sol.iterations) <= 8  # quadratic convergence from u = 0
        x = np.arange(1, n) / n
        errors.append(np.max(np.abs(np.asarray(sol.value) - bratu_exact(x, 1.0))))
    orders = np.log2(np.array(errors[:-1]) / np.array(errors[1:]))
    assert errors[-1] < 2e-5, errors
    np.testing.assert_allclose(orders, 2.0, atol=0.05)


def test_bratu_gradient_matches_finite_differences():
    lam, h = 1.0, 1e-4
    grad = float(jax.grad(bratu_mid)(lam))
    fd = (float(bratu_mid(lam + h)) - float(bratu_mid(lam - h))) / (2 * h)
    assert grad > 0
    np.testing.assert_allclose(grad, fd, rtol=1e-7)


def pytree_residual(x, a):
    """Root ``y = a0^(1/3)``, ``z = a1 - a0^(1/3)`` (unknowns and residual as a pytree)."""
    y, z = x["y"], x["z"]
    return {"y": y**3 - a[0], "z": z + y - a[1]}


def solve_pytree(a, **kwargs):
    x0 = {"y": jnp.asarray(1.0), "z": jnp.asarray(0.0)}
    return newton_solve(lambda x: pytree_residual(x, a), x0, DenseSolver(x0), tol=1e-13, **kwargs)


def test_pytree_root_and_closed_form_derivatives():
    a = jnp.array([8.0, 5.0])
    sol = solve_pytree(a)
    assert int(sol.result) == RESULTS.successful
    np.testing.assert_allclose([sol.value["y"], sol.value["z"]], [2.0, 3.0], rtol=1e-13)
    jac = jax.jacrev(lambda a: solve_pytree(a).value)(a)
    d = (1.0 / 3.0) * 8.0 ** (-2.0 / 3.0)  # d a0^(1/3) / d a0
    np.testing.assert_allclose(jac["y"], [d, 0.0], rtol=1e-12)
    np.testing.assert_allclose(jac["z"], [-d, 1.0], rtol=1e-12)
    jvp = jax.jvp(lambda a: solve_pytree(a).value["z"], (a,), (jnp.array([1.0, 0.0]),))[1]
    np.testing.assert_allclose(jvp, -d, rtol=1e-12)


def test_max_steps_reached():
    sol = solve_bratu(1.0, 16, max_steps=1)
    assert int(sol.result) == RESULTS.max_steps_reached and int(sol.iterations) == 1
    assert float(sol.residual) > 1e-10 and np.all(np.isfinite(np.asarray(sol.value)))


def test_nonfinite_initial_residual():
    u0 = jnp.full(7, jnp.nan)
    sol = newton_solve(lambda u: bratu_residual(u, 1.0), u0, DenseSolver(u0), tol=1e-10)
    assert int(sol.result) == RESULTS.nonfinite and int(sol.iterations) == 0  # no step taken


def test_line_search_failed_without_a_root():
    # x^2 + 1 has no real root: Newton reaches the minimum of |F| at x = 0, where J = 0
    fun = lambda x: x**2 + 1.0
    sol = newton_solve(fun, jnp.ones(1), DenseSolver(jnp.ones(1)), tol=1e-10, max_rejections=5)
    assert int(sol.result) == RESULTS.line_search_failed
    assert int(sol.iterations) < 60
    np.testing.assert_allclose(sol.value, 0.0, atol=1e-12)


def test_result_codes_under_jit_and_vmap():
    solve = jax.jit(jax.vmap(lambda lam, k: solve_bratu(lam, 16, max_steps=k).result))
    codes = solve(jnp.array([1.0, 1.0, 5.0]), jnp.array([60, 1, 60]))
    # lam = 5 exceeds the fold (lam* = 3.51): no solution, the iteration stagnates
    assert codes[0] == RESULTS.successful and codes[1] == RESULTS.max_steps_reached
    assert codes[2] in (RESULTS.line_search_failed, RESULTS.max_steps_reached)


def test_result_message():
    assert result_message(RESULTS.successful).startswith("successful")
    assert result_message(np.int32(2)).startswith("line_search_failed")
    with pytest.raises(ValueError, match="is not a valid RESULTS"):
        result_message(7)


def test_jacobian_at_the_root_is_the_analytic_one():
    # Bratu: J = (tridiag(1, -2, 1) / h^2 + lam diag(exp(u)))
    n, lam = 16, 1.0
    sol = solve_bratu(lam, n)
    h = 1.0 / n
    u = np.asarray(sol.value)
    jac = (np.diag(np.full(n - 2, 1.0), -1) + np.diag(np.full(n - 2, 1.0), 1)
           - 2.0 * np.eye(n - 1)) / h**2 + lam * np.diag(np.exp(u))  # fmt: skip
    np.testing.assert_allclose(sol.jacobian, jac, rtol=1e-14, atol=1e-12)


def test_a_root_as_initial_guess_takes_no_step():
    a = jnp.array([8.0, 5.0])
    x0 = {"y": jnp.asarray(2.0), "z": jnp.asarray(3.0)}  # the root
    sol = newton_solve(lambda x: pytree_residual(x, a), x0, DenseSolver(x0), tol=1e-13)
    assert int(sol.result) == RESULTS.successful and int(sol.iterations) == 0
    np.testing.assert_array_equal([sol.value["y"], sol.value["z"]], [2.0, 3.0])


def reference_newton(fun, jac, x0, *, tol, max_steps, max_step, max_halvings, max_rejections):
    """The documented globalisation in plain NumPy (module docstring of ``newton``): a
    step ``(J - sigma |diag J|) dx = -F`` capped at ``max_step``, halved until Armijo's
    test holds, rejected after ``max_halvings`` refusals (``sigma <- 10 sigma + 1e-3``),
    ``sigma <- sigma clip(|F_new|/|F_old|, 0.01, 1)`` after an accepted one. Returns the
    root, the iteration count, the residual evaluations and the Jacobians formed."""
    x = np.asarray(x0, float)
    f, jx = fun(x), jac(x)
    evaluations, jacobians = 1, 1
    m, sigma, it, rejected = f @ f, 0.0, 0, 0
    while np.max(np.abs(f)) > tol and it < max_steps and rejected < max_rejections:
        d = np.linalg.solve(jx - sigma * np.diag(np.abs(np.diag(jx))), -f)
        lam = min(1.0, max_step / np.max(np.abs(d)))
        halvings = 0
        while True:
            y = x + lam * d
            fy = fun(y)
            evaluations += 1
            my = fy @ fy if np.all(np.isfinite(fy)) else np.inf
            if my <= (1.0 - 1e-4 * lam) * m:
                sigma *= np.clip(np.sqrt(my / m), 0.01, 1.0)
                x, f, m = y, fy, my
                jx = jac(y)
                jacobians += 1
                it, rejected = it + 1, 0
                break
            halvings += 1
            if halvings >= max_halvings:
                sigma = 10.0 * sigma + 1e-3
                it, rejected = it + 1, rejected + 1
                break
            lam *= 0.5
    return x, it, evaluations, jacobians


class CountingSolver(DenseSolver):
    """:class:`DenseSolver` that counts the Jacobians it materialises (at run time)."""

    def __init__(self, x0, log):
        super().__init__(x0)
        self.log = log

    def assemble(self, lin):
        jax.debug.callback(lambda: self.log.append("J"))
        return super().assemble(lin)


ATAN_ROOT = np.array([0.3, -0.2, 0.5])


def atan_residual(x):
    # J = -diag(1 / (1 + (x - root)^2)) < 0: sigma damps the step (pseudo-time); a full
    # Newton step from |x - root| > 1.39 overshoots, so the line search halves and, with
    # few halvings, rejects steps
    return -jnp.arctan(x - ATAN_ROOT)


@pytest.mark.parametrize("max_halvings", [12, 2, 1])
def test_one_residual_evaluation_per_trial_and_a_jacobian_per_accepted_point(max_halvings):
    x0 = np.array([6.0, -4.0, 0.7])
    log = []

    def fun(x):
        jax.debug.callback(lambda: log.append("F"))
        return atan_residual(x)

    kwargs = dict(tol=1e-12, max_steps=60, max_step=50.0, max_halvings=max_halvings,
                  max_rejections=10)  # fmt: skip
    solve = jax.jit(lambda x: newton_solve(fun, x, CountingSolver(x0, log), **kwargs))
    sol = jax.block_until_ready(solve(jnp.asarray(x0)))
    jac = lambda x: np.diag(-1.0 / (1.0 + (x - ATAN_ROOT) ** 2))  # noqa: E731
    ref, it, evaluations, jacobians = reference_newton(
        lambda x: np.asarray(atan_residual(x)), jac, x0, **kwargs
    )
    assert int(sol.result) == RESULTS.successful
    assert int(sol.iterations) == it
    assert jacobians < evaluations  # some trial points were refused
    if max_halvings < 12:
        assert it > jacobians - 1  # and some steps rejected
    assert log.count("F") == evaluations  # F once per trial point (one linearisation)
    assert log.count("J") == jacobians  # J at accepted points only
    np.testing.assert_allclose(sol.value, ref, rtol=1e-13, atol=1e-15)
    np.testing.assert_allclose(sol.value, ATAN_ROOT, rtol=0, atol=2e-12)  # |x - root| ~ |F|


def _couette_slip(p):
    from jaxbc import couette

    flow = couette.CouetteFlow(wall_speed=p[2])
    wall = couette.Wall(mu=p[0], e_w=p[1], method="exact")
    sol = couette.solve_couette(flow, couette.Material(), wall, n_cells=32)
    return sol.slip[0] + 0.1 * sol.pressure / 1e3


def _riser_dpdz(p):
    from jaxbc import riser

    flow = riser.RiserFlow(radius=0.015, solids_flux=p[2], gas_flux=6.0)
    sol = riser.solve_riser(flow, riser.Gas(rho=1.2, mu=1.8e-5),
                            riser.Material(e=0.9, d_p=1.5e-4, rho_p=1500.0),
                            riser.Wall(mu=p[0], e_w=p[1]), n_cells=32)  # fmt: skip
    return sol.pressure_gradient


@pytest.mark.parametrize(
    "fun, p", [(_couette_slip, [0.3, 0.9, 1.0]), (_riser_dpdz, [0.3, 0.9, 20.0])]
)
def test_solver_reverse_mode_matches_forward_mode_and_finite_differences(fun, p):
    # reverse mode transposes the substitution by hand (banded.bordered_substitute_transpose),
    # forward mode applies it: they must agree to rounding, and both with central differences
    p = jnp.asarray(p)
    grad = np.asarray(jax.grad(fun)(p))
    eye = np.eye(p.shape[0])
    forward = np.array([float(jax.jvp(fun, (p,), (jnp.asarray(e),))[1]) for e in eye])
    np.testing.assert_allclose(grad, forward, rtol=1e-10, atol=1e-10 * np.max(np.abs(grad)))
    h = 1e-4 * np.asarray(p)
    central = np.array([(float(fun(p + hi * e)) - float(fun(p - hi * e))) / (2 * hi)
                        for hi, e in zip(h, eye, strict=True)])  # fmt: skip
    np.testing.assert_allclose(grad, central, rtol=1e-6, atol=1e-8 * np.max(np.abs(grad)))
