r"""One driver for every scene: a scene is a :class:`Problem`, solved by :func:`solve`.

A *scene* (Couette flow, the riser, a heat-conduction test problem) states only its physics:
the scaled unknowns' start, the discrete residual and its rounding-noise bound, the linear
solver of a Newton step, the size of a step for the cap, the map from the unknowns to its
dimensional fields, and the domain of its inputs. Everything else is here, once:

- the checks: every concrete input before anything is compiled (`ValueError` naming it);
  traced, the mask of valid inputs starts Newton at NaN, so a bad traced input gives
  `result = nonfinite` and NaN fields, never `successful`;
- one floating dtype for every input (Python floats and arrays share a compiled solve), the
  default tolerance per dtype;
- the three programs of :func:`~jaxbc._src.solvers.compile.implicit_solver` (the solve, its
  linearisation, its tangents), compiled once per scene and configuration;
- the Newton solve (:func:`~jaxbc._src.solvers.newton.newton_iterate`), the implicit
  derivatives (:func:`~jaxbc._src.solvers.newton.implicit_root` with the factors of the
  solve's last Jacobian), :func:`flag_nonfinite` on the fields, NaN fields when not converged;
- one solution type (:class:`Solution`: `converged`, `iterations`, `residual`, `result`, which
  a scene's solution class extends with its fields) and one error class
  (:class:`ConvergenceError`);
- `throw=True`: eagerly, :class:`ConvergenceError`; under `jit`, `vmap` or `grad`, a runtime
  check in the compiled program (a :func:`jax.debug.callback` that raises, as equinox's
  `error_if`): the call fails with an exception whose text names the result code.

The outcome codes, their messages and the error class are in
:mod:`jaxbc._src.solvers.results` (re-exported here).
"""

from __future__ import annotations

import abc
import dataclasses
from collections.abc import Callable
from typing import Any, ClassVar

import jax
import jax.numpy as jnp
import numpy as np

from jaxbc._src.domain import is_concrete, nan_where
from jaxbc._src.pytree import pytree
from jaxbc._src.solvers.batch import batch_shape, solve_batched
from jaxbc._src.solvers.compile import (
    FAST_COMPILE_OPTIONS,
    FUSION_OFF_OPTIONS,
    implicit_solver,
    use_fast,
)
from jaxbc._src.solvers.newton import NewtonSolution, implicit_root, newton_iterate
from jaxbc._src.solvers.results import (
    RESULTS,
    ConvergenceError,
    flag_nonfinite,
    raise_on_failure,
    result_message,
)
from jaxbc._src.solvers.walls import cast_leaves

__all__ = [
    "RESULTS",
    "ConvergenceError",
    "Problem",
    "Solution",
    "default_tol",
    "flag_nonfinite",
    "raise_on_failure",
    "result_message",
    "solve",
]


@pytree
class Solution:
    """What every solve returns: the Newton outcome; a scene's solution class adds its fields.

    A frozen dataclass registered as a JAX pytree (every field a leaf). Its four fields are
    keyword-only, so a scene's class (e.g. `CouetteSolution`) lists its own fields first in
    its constructor. When not converged every field a scene marks as a result is NaN.

    Parameters
    ----------
    converged : jax.Array
        `bool`, shape `()`: `result == RESULTS.successful`.
    iterations : jax.Array
        `int32`, shape `()`: Newton steps taken, accepted and rejected.
    residual : jax.Array
        Max-norm of the scaled residual at the last accepted iterate, shape `()`.
    result : jax.Array
        `int32`, shape `()`: the :class:`RESULTS` code.

    Raises
    ------
    ValueError
        Never: the fields are not checked.
    """

    converged: jax.Array = dataclasses.field(kw_only=True)
    iterations: jax.Array = dataclasses.field(kw_only=True)
    residual: jax.Array = dataclasses.field(kw_only=True)
    result: jax.Array = dataclasses.field(kw_only=True)


def default_tol(dtype) -> float:
    """The default Newton tolerance: `1e-12` in float64, `1e-4` in float32 or narrower."""
    return 1e-12 if jnp.finfo(dtype).bits >= 64 else 1e-4


class Problem(abc.ABC):
    r"""A scene's discrete equations: what :func:`solve` needs to know, and nothing else.

    Subclass it, set the class attributes, and define the methods marked *required* (an
    abstract base: a subclass without one of them cannot be instantiated). The
    driver builds one instance per program from the scene's `inputs` (a tuple of pytrees,
    every floating leaf already cast to one dtype, possibly traced) and the static grid size
    `n_cells`; the instance holds whatever the equations need (nondimensional parameters,
    the grid). Nothing here is traced twice: the residual and noise are traced once per
    program by the Newton loop.

    Class attributes
    ----------------
    name : str
        Names the scene in compile notes ("couette": "jaxbc.couette: compiling ...").
    title : str, optional
        Names it in error messages ("Couette": "Couette solve did not converge"); default
        `name`.
    solution : type
        The scene's :class:`Solution` subclass.
    error : type
        The error class raised with `throw=True` (:class:`ConvergenceError` or a subclass).
    grid_fields : tuple of str
        Fields of `outputs` that stay finite when the solve fails (cell centres).
    compile_options : dict
        XLA:CPU options of the top-level programs
        (:data:`~jaxbc._src.solvers.compile.FAST_COMPILE_OPTIONS` or a subset).
    batch_compile_options : dict
        XLA:CPU options of a top-level batched solve (:mod:`~jaxbc._src.solvers.batch`);
        default :data:`~jaxbc._src.solvers.compile.FUSION_OFF_OPTIONS`.

    Methods
    -------
    check(inputs, n_cells, tol, max_iter)
        *Required* (classmethod). Concrete inputs: raise `ValueError` naming a bad one;
        returns the mask of valid inputs (traced: a `bool` array).
    initial()
        *Required*. The unknowns' start, a pytree of scaled unknowns.
    residual(x)
        *Required*. The scaled residual, a pytree shaped like `x`.
    linear_solver()
        *Required*. The linear solver of a Newton step (`assemble`, `factor`,
        `substitute`; e.g. `banded.BorderedNewtonSolver`).
    outputs(x)
        *Required*. The scene's fields (a dict, names of `solution`'s fields) from the
        unknowns, in SI units.
    noise(x)
        Optional: a bound on the rounding error of each entry of `residual(x)`; `None`
        (the default) for a plain `max |F| <= tol`.
    residual_with_aux(x)
        Optional: `(residual(x), aux)`, `aux` any pytree of the residual's intermediate
        values (fluxes, closures). Defined, the Newton loop calls it instead of `residual`
        and the bound is `noise(x, aux)`: the loop then does not compute those values a
        second time for the bound (`residual` is still required: the derivatives use it).
    step_size(dx)
        Optional: the size of a Newton step for the cap (default: `max |dx|`).
    path(t)
        Optional, with the class attribute `stages > 0`: the scene's inputs along a
        continuation path, `t` (traced, the solve's dtype) from 0 (inputs from which the
        default start converges) to 1, where it must return `self.inputs` exactly. When
        Newton fails from the default start, the solve follows the path in `stages` steps,
        each started from the previous root (eagerly and under `jit`/`vmap` alike).
    dtype(inputs)
        Optional (classmethod): the floating dtype of the solve (default: that of every
        leaf of `inputs`).
    prepare(inputs, n_cells, max_iter)
        Optional (classmethod): called eagerly after the checks, before the cast; returns
        the inputs (the riser computes its grid-sequenced start here).
    retry(inputs, n_cells, max_iter)
        Optional (classmethod): a second start strategy, taken once when the solve from
        :meth:`prepare`'s start failed and its outcome is known now (an eager call; under
        `jit`/`vmap` the outcome is traced and nothing is retried). Called with the caller's
        `inputs` (before :meth:`prepare`); returns the inputs to solve instead, already
        prepared (e.g. with a coarse grid's solution as the start: grid sequencing), or
        `None` (the default): no retry, the failure stands.
    """

    name: ClassVar[str] = "solve"
    #: names the scene in error messages ("Couette" gives "Couette solve did not converge")
    title: ClassVar[str | None] = None
    solution: ClassVar[type] = Solution
    error: ClassVar[type] = ConvergenceError
    grid_fields: ClassVar[tuple[str, ...]] = ()
    compile_options: ClassVar[dict] = FAST_COMPILE_OPTIONS
    #: XLA:CPU options of a top-level batched solve: the fusion emitters off, LLVM optimised
    #: (a batch's run time weighs more than a single solve's; `benchmarks/batch.py`)
    batch_compile_options: ClassVar[dict] = FUSION_OFF_OPTIONS
    #: `noise(x)`, or `None`: override with a method to give the rounding-noise bound
    noise: ClassVar[Callable[[Any], Any] | None] = None
    #: appended to the failure message: the scene's documented range that converges
    failure_hint: ClassVar[str] = ""
    #: stages of the continuation along :meth:`path` when the default start fails (0: none)
    stages: ClassVar[int] = 0

    def __init__(self, inputs: tuple, n_cells: int):
        self.inputs = inputs
        self.n_cells = n_cells

    @classmethod
    @abc.abstractmethod
    def check(cls, inputs: tuple, n_cells: int, tol: Any, max_iter: Any) -> Any:
        """*Required*: see the class docstring."""

    @abc.abstractmethod
    def initial(self) -> Any:
        """*Required*: see the class docstring."""

    @abc.abstractmethod
    def residual(self, x: Any) -> Any:
        """*Required*: see the class docstring."""

    def residual_with_aux(self, x: Any) -> tuple[Any, Any]:
        raise NotImplementedError  # optional: see the class docstring

    @abc.abstractmethod
    def linear_solver(self) -> Any:
        """*Required*: see the class docstring."""

    @abc.abstractmethod
    def outputs(self, x: Any) -> dict:
        """*Required*: see the class docstring."""

    def step_size(self, dx: Any) -> jax.Array:
        return jnp.max(jnp.stack([jnp.max(jnp.abs(a)) for a in jax.tree_util.tree_leaves(dx)]))

    def path(self, t: jax.Array) -> tuple:
        raise NotImplementedError  # optional, with `stages > 0`: see the class docstring

    @classmethod
    def dtype(cls, inputs: tuple) -> Any:
        return jnp.result_type(*jax.tree_util.tree_leaves(inputs), float)

    @classmethod
    def prepare(cls, inputs: tuple, n_cells: int, max_iter: Any) -> tuple:
        return inputs

    @classmethod
    def retry(cls, inputs: tuple, n_cells: int, max_iter: Any) -> tuple | None:
        return None


# ----------------------------------------------------------------------------------------------
# The three programs of a scene (compile.implicit_solver), built once per Problem class.


def _cast(problem: type[Problem], inputs, tol, max_iter):
    dtype = problem.dtype(inputs)
    inputs = cast_leaves(inputs, dtype)
    return inputs, jnp.asarray(tol, dtype), jnp.asarray(max_iter, jnp.int32)


def _solution(p: Problem, sol) -> Solution:
    """The scene's solution from a Newton solution: SI fields, NaN unless converged."""
    out = p.outputs(sol.value)
    grid = {k: out.pop(k) for k in p.grid_fields}
    # a converged solve whose SI outputs overflow (wall_speed ~ 1e300) is `nonfinite`
    result = flag_nonfinite(sol.result, (sol.value, out))
    converged = result == RESULTS.successful
    # never a quiet wrong answer: NaN fields, and NaN tangents too (a product, not a `where`,
    # whose tangent would be 0: the gradient of a failed member of a `vmap` was 0.0)
    nan_unless = nan_where(jnp.logical_not(converged), 1.0)
    bad = lambda a: a * nan_unless.astype(a.dtype)  # noqa: E731
    return p.solution(
        **grid,
        **{k: bad(v) for k, v in out.items()},
        converged=converged,
        iterations=sol.iterations,
        residual=sol.residual,
        result=result,
    )


def _masked(ok, x0):
    """A non-finite or out-of-range input starts Newton at NaN: `nonfinite`, NaN fields."""
    return jax.tree_util.tree_map(lambda a: nan_where(jnp.logical_not(ok), a), x0)


def _newton(p: Problem, x0, tol, max_iter):
    aux = type(p).residual_with_aux is not Problem.residual_with_aux
    return newton_iterate(p.residual_with_aux if aux else p.residual, x0, p.linear_solver(),
                          tol=tol, max_steps=max_iter, step_size=p.step_size, noise=p.noise,
                          has_aux=aux)  # fmt: skip


def _continued(problem: type[Problem], p: Problem, ok, n, tol, max_iter):
    """The start strategy of a scene with a :meth:`Problem.path`: Newton from the default
    start; if that fails, continuation along the path, `t = 0, 1/K, ..., 1` (`K =
    problem.stages`), the first stage from its own default start and each later one from the
    previous root, stopping at the first failed stage (reported: its code, NaN fields).

    One `while_loop` over the stages with the Newton solve as its body, so the residual is
    traced into the program once (stage 0 is the plain solve, `t = 1`); a solve that
    converges from the default start runs one pass (under `vmap`, the loop runs while any
    member continues). The last stage solves the target inputs themselves (the path must
    return them at `t = 1`): its root and Jacobian are the target's, for the derivatives.
    `max_iter` bounds each stage; `iterations` are those of the last stage (as the riser's
    grid sequence reports its last level's).
    """
    stages = problem.stages
    x_init = p.initial()
    dtype = jnp.result_type(*jax.tree_util.tree_leaves(x_init))

    def stage(k, x_prev):
        t = jnp.where(k == 0, 1.0, (k - 1) / stages).astype(dtype)
        q = problem(p.path(t), n)
        x0 = jax.tree_util.tree_map(lambda g, a: jnp.where(k <= 1, g, a), q.initial(), x_prev)
        return _newton(q, _masked(ok, x0), tol, max_iter)

    def body(carry):
        k, prev, _ = carry
        sol = stage(k, prev.value)
        failed = sol.result != RESULTS.successful
        # after stage 0 go on only if it failed (and the inputs are valid); after a stage of
        # the path only if it converged and was not the last (t = 1)
        go = jnp.where(k == 0, failed & ok, ~failed & (k <= stages))
        return k + 1, sol, go

    zeros = lambda a: jnp.zeros(a.shape, a.dtype)  # noqa: E731
    shapes = jax.eval_shape(lambda: p.linear_solver().assemble(lambda t: t))
    start = NewtonSolution(
        value=x_init, result=jnp.zeros((), jnp.int32), iterations=jnp.zeros((), jnp.int32),
        residual=jnp.zeros((), dtype), jacobian=jax.tree_util.tree_map(zeros, shapes),
    )  # fmt: skip
    zero = jnp.zeros((), jnp.int32)
    _, sol, _ = jax.lax.while_loop(lambda c: c[2], body, (zero, start, jnp.asarray(True)))
    return sol


def _programs(problem: type[Problem]) -> Callable:
    def split(args):
        n_inputs = len(args) - 3
        return args[:n_inputs], args[n_inputs], args[n_inputs + 1], args[n_inputs + 2]

    def forward(*args):
        inputs, n, tol, max_iter = split(args)
        inputs, tol, max_iter = _cast(problem, inputs, tol, max_iter)
        ok = problem.check(inputs, n, tol, max_iter)  # traced: a mask
        p = problem(inputs, n)
        if problem.stages:
            sol = _continued(problem, p, ok, n, tol, max_iter)
        else:
            sol = _newton(p, _masked(ok, p.initial()), tol, max_iter)
        return _solution(p, sol), sol

    def factor(sol, *args):
        inputs, n, tol, max_iter = split(args)
        inputs, *_ = _cast(problem, inputs, tol, max_iter)
        p = problem(inputs, n)
        return p.linear_solver().factor(sol.jacobian, jnp.zeros((), sol.residual.dtype))

    def finish(sol, factors, *args):
        inputs, n, tol, max_iter = split(args)
        inputs, *_ = _cast(problem, inputs, tol, max_iter)
        p = problem(inputs, n)
        x = implicit_root(p.residual, sol.value, p.linear_solver(), factors)
        return _solution(p, dataclasses.replace(sol, value=x))

    programs: dict[int, Callable] = {}

    def run(inputs, n, tol, max_iter):
        # the static grid size follows the inputs, one argument each (a gradient linearises
        # only the inputs whose tangents are not zero)
        key = len(inputs)
        if key not in programs:
            programs[key] = implicit_solver(
                forward, factor, finish, static_argnum=key, name=problem.name,
                options=problem.compile_options,
            )  # fmt: skip
        return programs[key](*inputs, n, tol, max_iter)

    run.forward = forward  # the solve's program, for profiling (benchmarks, tests)
    return run


_PROGRAMS: dict[type, Callable] = {}
_BATCHED: dict[type, Callable] = {}


def _batched(problem: type[Problem], run: Callable) -> Callable:
    """The batched solve of a scene (:mod:`jaxbc._src.solvers.batch`): one program per grid,
    batch shape and input structure, compiled with the scene's options for a top-level
    call on a CPU (as its single solves are)."""
    fun = _BATCHED.get(problem)
    if fun is None:

        def batched(inputs, grid, tol, max_iter, shape):
            return solve_batched(lambda ins: run(ins, grid, tol, max_iter), inputs, shape)

        options = problem.batch_compile_options
        fast = jax.jit(batched, static_argnums=(1, 4), compiler_options=options)
        plain = jax.jit(batched, static_argnums=(1, 4))

        def fun(inputs, grid, tol, max_iter, shape):
            top = use_fast((inputs, tol, max_iter))
            return (fast if top else plain)(inputs, grid, tol, max_iter, shape)

        _BATCHED[problem] = fun
    return fun


def _failed_now(result) -> bool:
    """Whether a solve's outcome is known now (eager) and not `successful` for every member."""
    return is_concrete(result) and bool(np.any(np.asarray(result) != RESULTS.successful))


def solve(
    problem: type[Problem],
    inputs: tuple,
    *,
    n_cells: int,
    tol: float | None = None,
    max_iter: int = 60,
    throw: bool = True,
) -> Any:
    r"""Solve a scene's discrete equations by Newton's method, with implicit derivatives.

    Checks the inputs (:meth:`Problem.check`), prepares them (:meth:`Problem.prepare`),
    casts every leaf to the solve's floating dtype, runs the scene's compiled solve (three
    programs per scene and configuration, see :mod:`jaxbc._src.solvers.compile`), solves
    once more from the scene's second start (:meth:`Problem.retry`) when an eager solve
    failed, and raises on failure when `throw` is set. Differentiable with respect to every floating
    leaf of `inputs` (implicit function theorem at the root); `jit`- and `vmap`-able.

    Parameters
    ----------
    problem : type
        A :class:`Problem` subclass (the scene).
    inputs : tuple
        The scene's inputs, pytrees (`None` allowed); each a separate argument of the
        compiled programs.
    n_cells : int or tuple of int
        The grid size (static: one compiled solve per value), a tuple for a scene on a
        two-dimensional grid.
    tol : float, optional
        Newton tolerance on the max-norm of the scaled residual (every entry within `tol`
        of its rounding-noise bound when the scene gives one); default :func:`default_tol`
        of the solve's dtype. May be traced.
    max_iter : int
        Newton iteration limit, accepted and rejected steps together (may be traced).
    throw : bool
        Raise `problem.error` (a :class:`ConvergenceError`) when the solve fails:
        eagerly, or under `jit`/`vmap`/`grad` from inside the compiled program (a
        runtime check; JAX reports it as a `JaxRuntimeError` with the message). With
        `throw=False` a failed solve returns `converged = False`, its code and NaN fields.

    Returns
    -------
    Solution
        `problem.solution`: the scene's fields and the Newton outcome.

    Raises
    ------
    ValueError
        From :meth:`Problem.check`, for a concrete bad input, before anything is compiled.
    ConvergenceError
        With `throw=True`, when the solve fails (`problem.error`).
    """
    problem.check(inputs, n_cells, 1.0 if tol is None else tol, max_iter)
    if tol is None:
        tol = default_tol(problem.dtype(inputs))
    run = _PROGRAMS.get(problem)
    if run is None:
        run = _PROGRAMS[problem] = _programs(problem)
    # the grid is static: an int, or a tuple of ints (a two-dimensional scene)
    grid = tuple(map(int, n_cells)) if isinstance(n_cells, tuple) else int(n_cells)

    def attempt(prepared):
        # every leaf an array of one dtype: Python floats and arrays then share a compiled
        # solve
        cast, tol_, max_iter_ = _cast(problem, prepared, tol, max_iter)
        shape = batch_shape(cast)
        if shape:
            return _batched(problem, run)(tuple(cast), grid, tol_, max_iter_, shape), tol_
        return run(tuple(cast), grid, tol_, max_iter_), tol_

    sol, tol_used = attempt(problem.prepare(inputs, n_cells, max_iter))
    if _failed_now(sol.result):
        again = problem.retry(inputs, n_cells, max_iter)
        if again is not None:
            sol, tol_used = attempt(again)
    if throw:
        what = f"{problem.title or problem.name} solve"
        raise_on_failure(sol, tol_used, problem.error, what, problem.failure_hint,
                         scene=problem.name)  # fmt: skip
    return sol
