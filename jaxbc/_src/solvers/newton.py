r"""Globalised Newton's method with implicit differentiation, for any residual pytree.

:func:`newton_solve` finds `x` with `F(x) = 0` for a residual `F` mapping a pytree to a
pytree of the same structure. The caller supplies the linear algebra (:class:`LinearSolver`),
as lineax supplies it to optimistix, in three parts: `assemble` materialises `J` from the
linear map `t -> J t` that :func:`jax.linearize` gives at a point, `factor` factors
`J - sigma D` for a damping `sigma`, `D` a non-negative diagonal the caller chooses (the
"transient" unknowns of a pseudo-time continuation, scaled by `|J_ii|`), and `substitute`
solves with the factors.

Globalisation: the Newton step `(J - sigma D) dx = -F` is capped at `max_step` (in the
norm `step_size`) and halved until `|F|^2` decreases by Armijo's rule. Every trial point
is evaluated by one :func:`jax.linearize` of `F` (as optimistix's Newton does): its value
for the Armijo test and the linear map, which an accepted point alone turns into `J`
(coloured JVPs and transposes of that map, in a `cond`), so the residual appears in the
compiled loop once, not again for the Jacobian or in a separate line search, and a refused
point costs one evaluation of `F`. If `max_halvings` halvings do not do, the step is
rejected and `sigma` raised tenfold (a shorter pseudo-time step; the next step is solved
from the `J` and `F` kept at `x`); after an accepted step `sigma` follows the residual (switched
evolution relaxation,
`sigma <- sigma clip(|F_new|/|F_old|, 0.01, 1)`), so the iteration ends as Newton,
quadratically. `sigma = 0` is plain Newton, where it starts.

Derivatives come from the implicit function theorem (:func:`implicit_root`, a
:func:`jax.custom_jvp` rule as :func:`jax.lax.custom_root` gives, but traced only when
differentiating): the tangent of the solution solves `J dx = -dF/dtheta dtheta` with the
same linear solver at `sigma = 0`, never by differentiating the iterations; reverse mode
transposes that linear solve (the banded solver's substitution carries its own transpose,
:func:`~jaxbc._src.solvers.banded.bordered_substitute_transpose`).

The outcome is an integer :class:`RESULTS` code (as diffrax and optimistix report theirs),
never an exception: the driver (:mod:`jaxbc._src.solvers.driver`) raises or flags it. The
codes, their messages, :func:`flag_nonfinite` and :func:`raise_on_failure` live in
:mod:`jaxbc._src.solvers.results` and are re-exported here.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from typing import Any, Protocol

import jax
import jax.numpy as jnp

from jaxbc._src.pytree import pytree
from jaxbc._src.solvers.results import (  # re-exported: the codes live with the driver
    RESULTS,
    flag_nonfinite,
    raise_on_failure,
    result_message,
)

__all__ = [
    "RESULTS",
    "LinearSolver",
    "NewtonSolution",
    "factor_at",
    "flag_nonfinite",
    "implicit_root",
    "newton_iterate",
    "newton_solve",
    "raise_on_failure",
    "result_message",
]


class LinearSolver(Protocol):
    """How :func:`newton_solve` solves `(J - sigma D) dx = rhs` (see the module).

    `assemble(lin) -> system`: `lin(t) = J t` is the Jacobian of `F` at one point as a
    linear map (a :func:`jax.linearize` result: `t` and `J t` are pytrees shaped like the
    unknowns and the residual); it may be applied under `vmap` and transposed with
    :func:`jax.linear_transpose`, and `F` is not evaluated again by either. `system` is `J`
    in whatever form `factor` takes. The loop calls it at accepted points only.
    `factor(system, sigma) -> factors` for a scalar `sigma >= 0`; `sigma = 0` must be
    `J` itself (it gives the implicit derivatives). `substitute(factors, rhs) -> dx` must
    be linear in `rhs` (transposable) for reverse-mode derivatives. Optionally
    `substitute_step(factors, rhs)`: the same solve for the loop's Newton steps, which are
    never differentiated (e.g. without the machinery of a custom transpose, which only
    costs tracing there); default `substitute`. A solver without pseudo-time may ignore
    `sigma`; a rejected step then only shortens the line search.
    """

    def assemble(self, lin: Callable[[Any], Any]) -> Any: ...

    def factor(self, system: Any, sigma: jax.Array) -> Any: ...

    def substitute(self, factors: Any, rhs: Any) -> Any: ...


@pytree
class NewtonSolution:
    """Result of :func:`newton_solve`.

    `value`: the last accepted iterate (the root when `result` is `successful`), carrying
    implicit derivatives. `result`: a :class:`RESULTS` code (`int32`). `iterations`:
    steps taken, accepted or rejected (`int32`). `residual`: `max |F|` at `value`.
    `jacobian`: the linear solver's `system` (`J`) at `value`, as the last pass
    assembled it; factored, it gives the implicit derivatives without a new assembly.
    """

    value: Any
    result: jax.Array
    iterations: jax.Array
    residual: jax.Array
    jacobian: Any = None


def _sqnorm(tree) -> jax.Array:
    return sum(jnp.sum(leaf**2) for leaf in jax.tree_util.tree_leaves(tree))


def _maxnorm(tree) -> jax.Array:
    leaves = jax.tree_util.tree_leaves(tree)
    return jnp.max(jnp.stack([jnp.max(jnp.abs(leaf)) for leaf in leaves]))


def _axpy(lam, dx, x):
    return jax.tree_util.tree_map(lambda a, b: a + lam * b, x, dx)


def _excess(f, noise) -> jax.Array:
    """`max(|F| - noise)` over every entry: how far `F` lies above its rounding error."""
    pairs = zip(jax.tree_util.tree_leaves(f), jax.tree_util.tree_leaves(noise), strict=True)
    # a bound that is not finite (a degenerate state) allows nothing: the plain test there
    bound = lambda b: jnp.where(jnp.isfinite(b), b, 0.0)  # noqa: E731
    return jnp.max(jnp.stack([jnp.max(jnp.abs(a) - bound(b)) for a, b in pairs]))


def _iterate(
    fun, x0, linear_solver, tol, max_steps, max_step, step_size, max_halvings, max_rejections,
    noise=None, has_aux=False,
):  # fmt: skip
    """The globalised Newton loop (not differentiated). Returns `x, aux`.

    One `while_loop`; each pass evaluates a trial point `y = x + lam dx` by one
    :func:`jax.linearize` of `F` (one site of the residual in the program: its value and the
    linear map `J` share the primal). Accepted, `y` becomes `x`: `J` is materialised from the
    linear map (`linear_solver.assemble`, inside a `cond`, so a refused point costs `F`
    alone) and the next step is solved there. Refused, `lam` is halved; after
    `max_halvings` refusals the step is rejected: `sigma` rises and the next step is
    solved at `x` again from the `J` and `F` kept there (the first pass evaluates `x0`).
    """
    dtype = jnp.result_type(*jax.tree_util.tree_leaves(x0))
    inf = jnp.asarray(jnp.inf, dtype)
    zero = jnp.asarray(0, jnp.int32)
    where = lambda c, a, b: jax.tree_util.tree_map(lambda u, v: jnp.where(c, u, v), a, b)  # noqa: E731
    substitute = getattr(linear_solver, "substitute_step", linear_solver.substitute)

    def body(state):
        x, fx, jac, f0, dx, lam, sigma, it, halvings, rejected, res, err, first, nonfinite = state
        y = _axpy(lam, dx, x)
        if has_aux:  # the noise bound from the residual's own intermediate values
            fy, lin, aux = jax.linearize(fun, y, has_aux=True)
            bound = None if noise is None else noise(y, aux)
        else:
            fy, lin = jax.linearize(fun, y)
            bound = None if noise is None else noise(y)
        # the convergence test: every entry within tol of its own rounding error
        e = _maxnorm(fy) if bound is None else _excess(fy, bound)
        m = _sqnorm(fy)
        m = jnp.where(jnp.isfinite(m), m, jnp.inf)
        accept = first | (m <= (1.0 - 1e-4 * lam) * f0)  # Armijo; the first pass is taken
        step = ~first & accept  # a step ends accepted ...
        give_up = ~accept & (halvings + 1 >= max_halvings)  # ... or rejected
        sigma = jnp.where(step, sigma * jnp.clip(jnp.sqrt(m / f0), 0.01, 1.0), sigma)
        sigma = jnp.where(give_up, 10.0 * sigma + _SIGMA_MIN, sigma)
        x = where(accept, y, x)
        fx = where(accept, fy, fx)
        f0 = jnp.where(accept, m, f0)
        res = jnp.where(accept, _maxnorm(fy), res)
        err = jnp.where(accept, e, err)
        nonfinite = nonfinite | (first & ~jnp.isfinite(m))
        it = it + (step | give_up).astype(jnp.int32)
        rejected = jnp.where(step, 0, rejected + give_up.astype(jnp.int32))
        # J only where it is used: at an accepted point (a refused one is never a base)
        jac = jax.lax.cond(accept, lambda _: linear_solver.assemble(lin), lambda _: jac, None)

        def new_step(_):
            factors = linear_solver.factor(jac, sigma)
            d = substitute(factors, jax.tree_util.tree_map(jnp.negative, fx))
            big = step_size(d)
            return d, jnp.minimum(1.0, max_step / jnp.where(big > 0, big, 1.0))

        # a new step from x (accepted, or kept with a higher sigma), none once converged
        dx, lam = jax.lax.cond(
            (accept | give_up) & (err > tol), new_step, lambda _: (dx, 0.5 * lam), None
        )
        halvings = jnp.where(accept | give_up, 0, halvings + 1)
        done = jnp.asarray(False)  # not the first pass
        return x, fx, jac, f0, dx, lam, sigma, it, halvings, rejected, res, err, done, nonfinite

    def cond(state):
        *_, it, _, rejected, _, err, _, nonfinite = state
        return (err > tol) & (it < max_steps) & (rejected < max_rejections) & ~nonfinite

    zeros = jax.tree_util.tree_map(jnp.zeros_like, x0)
    f_shape = jax.eval_shape(fun, x0)
    f_shape = f_shape[0] if has_aux else f_shape
    f_zeros = jax.tree_util.tree_map(lambda a: jnp.zeros(a.shape, a.dtype), f_shape)
    scalar = lambda v: jnp.asarray(v, dtype)  # noqa: E731
    # the system's structure depends on the unknowns only: that of the identity map's is
    # found without tracing F
    shapes = jax.eval_shape(lambda: linear_solver.assemble(lambda t: t))
    jac0 = jax.tree_util.tree_map(lambda a: jnp.zeros(a.shape, a.dtype), shapes)
    init = (x0, f_zeros, jac0, inf, zeros, scalar(0.0), scalar(0.0), zero, zero, zero, inf, inf,
            jnp.asarray(True), jnp.asarray(False))  # fmt: skip
    x, _, jac, *_, it, _, rejected, res, err, _, nonfinite = jax.lax.while_loop(cond, body, init)
    result = jnp.select(
        [err <= tol, nonfinite, rejected >= max_rejections],
        [RESULTS.successful, RESULTS.nonfinite, RESULTS.line_search_failed],
        RESULTS.max_steps_reached,
    )
    # aux gets zero tangents, which integer arrays cannot take: pass floats.
    return x, (it.astype(dtype), res, result.astype(dtype), jac)


_SIGMA_MIN = 1e-3  # pseudo-time after the first rejected step: sigma = 10 sigma + _SIGMA_MIN


def _default_step_size(dx) -> jax.Array:
    return _maxnorm(dx)


def implicit_root(
    fun: Callable[[Any], Any], x: Any, linear_solver: LinearSolver, factors: Any = None
) -> Any:
    r"""`x`, a root of `fun`, with the derivatives of the implicit function theorem.

    The value is `x` unchanged (no derivative flows into `x` itself); the tangent with
    respect to the parameters `theta` that `fun` closes over solves
    `J dx = -(dF/dtheta) dtheta` at `x` with `linear_solver` at `sigma = 0`. A
    :func:`jax.custom_jvp` rule, traced only when differentiating; reverse mode transposes
    the linear solve. :func:`newton_solve` ends with it; a solver that found the root in one
    program can attach the derivatives in another.

    Parameters
    ----------
    fun : callable
        Residual `F`, as for :func:`newton_solve`.
    x : pytree
        A root of `F` (the derivatives are those of the root through `x`).
    linear_solver : LinearSolver
        As for :func:`newton_solve`.
    factors : pytree, optional
        :func:`factor_at` `(fun, x, linear_solver)`, computed beforehand (e.g. in another
        program); then the rule only calls `linear_solver.substitute`.

    Returns
    -------
    pytree
        `x`, carrying implicit derivatives.
    """
    converted, consts = jax.closure_convert(fun, x)
    return _implicit_root(jax.jit(converted), consts, x, linear_solver, factors)


def factor_at(fun: Callable[[Any], Any], x: Any, linear_solver: LinearSolver) -> Any:
    """`linear_solver`'s factors of the Jacobian of `fun` at `x` (`sigma = 0`)."""
    converted, consts = jax.closure_convert(fun, x)
    residual = jax.jit(converted)
    _, lin = jax.linearize(lambda y: residual(y, *consts), x)
    system = linear_solver.assemble(lin)
    dtype = jnp.result_type(*jax.tree_util.tree_leaves(x))
    return linear_solver.factor(system, jnp.zeros((), dtype))


def _implicit_root(residual, consts, x, linear_solver, factors=None):
    def factors_at(x_, consts_):
        return factor_at(lambda y: residual(y, *consts_), x_, linear_solver)

    @jax.custom_jvp
    def known(factors, x, consts):
        return factors

    @known.defjvp
    def known_jvp(primals, tangents):
        # factors computed beforehand, standing for those at (x, consts): their value, and the
        # derivative of the factorisation, which only a second derivative asks for
        factors, x, consts = primals
        _, dx, dc = tangents
        return factors, jax.jvp(factors_at, (x, consts), (dx, dc))[1]

    @jax.custom_jvp
    def root(consts, x, factors):
        return x

    @root.defjvp
    def root_jvp(primals, tangents):
        consts, x, factors = primals
        # the root and the factors as functions of `consts` again, so that differentiating
        # this rule (a second derivative) sees dx/dconsts and dJ/dconsts
        x = root(consts, x, factors)
        fac = factors_at(x, consts) if factors is None else known(factors, x, consts)
        _, rhs = jax.jvp(lambda c: residual(x, *c), (consts,), (tangents[0],))
        rhs = jax.tree_util.tree_map(jnp.negative, rhs)
        return x, linear_solver.substitute(fac, rhs)

    stop = jax.lax.stop_gradient
    return root(tuple(consts), stop(x), None if factors is None else stop(factors))


def newton_iterate(
    fun: Callable[[Any], Any],
    x0: Any,
    linear_solver: LinearSolver,
    *,
    tol: Any,
    max_steps: Any = 60,
    max_step: float = 2.0,
    step_size: Callable[[Any], jax.Array] | None = None,
    max_halvings: int = 12,
    max_rejections: int = 10,
    noise: Callable[..., Any] | None = None,
    has_aux: bool = False,
) -> NewtonSolution:
    """:func:`newton_solve` without derivatives: the root, its code and the last Jacobian.

    The program a solver runs forward; the derivatives come separately, from
    :func:`implicit_root` with the factors of `solution.jacobian` (as
    :mod:`jaxbc._src.solvers.compile` attaches them), so the forward program holds no
    factorisation or implicit root it does not use. Arguments as :func:`newton_solve`;
    `value` carries no derivatives. With `has_aux`, `fun(x)` returns `(F, aux)` and the
    bound is `noise(x, aux)`: it can use the residual's intermediate values (fluxes,
    closures) instead of computing them a second time in the loop.
    """
    step_size = _default_step_size if step_size is None else step_size
    # the loop is not differentiated: it sees the parameters without their tangents
    converted, consts = jax.closure_convert(fun, x0)
    residual = jax.jit(converted)  # traced once; each use binds the cached jaxpr
    frozen = [jax.lax.stop_gradient(c) for c in consts]
    if noise is not None:
        example = (x0, jax.eval_shape(fun, x0)[1]) if has_aux else (x0,)
        noise_of, noise_consts = jax.closure_convert(noise, *example)
        frozen_noise = [jax.lax.stop_gradient(c) for c in noise_consts]
        noise = lambda *a: noise_of(*a, *frozen_noise)  # noqa: E731
    x, (it, res, result, jac) = _iterate(
        lambda x: residual(x, *frozen), jax.lax.stop_gradient(x0), linear_solver, tol,
        max_steps, max_step, step_size, max_halvings, max_rejections, noise, has_aux,
    )  # fmt: skip
    return NewtonSolution(
        value=x,
        result=result.astype(jnp.int32),
        iterations=it.astype(jnp.int32),
        residual=res,
        jacobian=jac,
    )


def newton_solve(
    fun: Callable[[Any], Any],
    x0: Any,
    linear_solver: LinearSolver,
    *,
    tol: Any,
    max_steps: Any = 60,
    max_step: float = 2.0,
    step_size: Callable[[Any], jax.Array] | None = None,
    max_halvings: int = 12,
    max_rejections: int = 10,
    noise: Callable[[Any], Any] | None = None,
) -> NewtonSolution:
    r"""Solve `fun(x) = 0` by globalised Newton; differentiable by the implicit function theorem.

    Parameters
    ----------
    fun : callable
        Residual `F`: a pytree of float arrays to a pytree of the same structure. Every
        parameter it depends on (closed over) gets implicit derivatives.
    x0 : pytree
        Initial guess (its derivatives are zero: the root does not depend on it).
    linear_solver : LinearSolver
        `assemble`, `factor` and `substitute` for `(J - sigma D) dx = rhs`; see
        :class:`LinearSolver`. It must hold no traced arrays (it is closed over by a
        `custom_jvp` rule).
    tol : float or array
        Tolerance on `max |F|` (may be traced).
    max_steps : int or array
        Iteration limit, accepted and rejected steps together (may be traced).
    max_step : float
        Cap on `step_size(dx)` of a full step (for unknowns in log variables: a factor
        `e^2`).
    step_size : callable, optional
        Size of a step `dx` for the cap; default `max |dx|` over every leaf.
    max_halvings : int
        Step halvings per line search before the step is rejected (static).
    max_rejections : int
        Consecutive rejected steps (each raising `sigma` tenfold) before giving up with
        `line_search_failed` (may be traced).
    noise : callable, optional
        `noise(x)`, shaped like `F`: a bound on the rounding error of each entry of `F` at `x`
        (machine epsilon times the magnitudes its terms cancel from). Given, the solve has
        converged when every entry lies within `tol` of its own bound, `|F_i| <= tol +
        noise_i`: the tolerance follows the attainable floor, which on fine grids can exceed
        a fixed `tol`. Default: `|F_i| <= tol`.

    Returns
    -------
    NewtonSolution
        The last accepted iterate, a :class:`RESULTS` code, the iteration count, `max |F|`
        and the Jacobian there. Failures are reported in `result`, never raised.
    """
    sol = newton_iterate(
        fun, x0, linear_solver, tol=tol, max_steps=max_steps, max_step=max_step,
        step_size=step_size, max_halvings=max_halvings, max_rejections=max_rejections,
        noise=noise,
    )  # fmt: skip
    # the loop's last Jacobian serves the derivatives (unused, XLA drops the factorisation)
    factors = linear_solver.factor(sol.jacobian, jnp.zeros((), sol.residual.dtype))
    return dataclasses.replace(sol, value=implicit_root(fun, sol.value, linear_solver, factors))
