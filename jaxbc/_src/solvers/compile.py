r"""How the solvers are compiled: XLA options for a fast first call, and a note on stderr.

A solve is one XLA program (a Newton loop around a banded Jacobian of the discrete equations);
on a CPU its compilation, not its run, is what a user waits for. :func:`implicit_solver`
compiles a solver's top-level calls with XLA:CPU options that cut it by 2-3x (the Couette
solve, 200 cells: 5.9 s -> 2.4 s on 2 cores) for about twice the run time of a converged
solve (9 -> 18 ms): the fusion emitters off and LLVM's optimisation level 0. Calls inside a user's
own `jit`, `vmap` or `grad` are compiled by that transformation with XLA's defaults (the
way to get the fastest runs for many solves). On other backends, or a jaxlib that lacks the
options, nothing changes.

Each compilation of a top-level call is announced first, as one INFO record of the logger
`jaxbc.solvers` (it takes seconds). The library logs through `logging.getLogger("jaxbc")`
with a `logging.NullHandler`, so nothing is shown unless the application configures logging:
`logging.basicConfig(level=logging.INFO)` shows the notes on stderr, or
`logging.getLogger("jaxbc.solvers").setLevel(logging.WARNING)` silences them under a
configured root logger.
"""

from __future__ import annotations

import functools
import logging
from collections.abc import Callable

import jax
import jax.numpy as jnp
import numpy as np

from jaxbc._src.domain import is_concrete
from jaxbc._src.tangents import is_zero as _is_zero

__all__ = ["FAST_COMPILE_OPTIONS", "FUSION_OFF_OPTIONS", "implicit_solver"]

#: The library's logger; silent by default (a `NullHandler`: the application decides).
logging.getLogger("jaxbc").addHandler(logging.NullHandler())
#: Compile notes (INFO): one record before each program a top-level call compiles.
logger = logging.getLogger("jaxbc.solvers")

#: XLA:CPU options for the solvers' top-level calls (see the module).
FAST_COMPILE_OPTIONS = {"xla_cpu_use_fusion_emitters": False, "xla_backend_optimization_level": 0}
#: Fusion emitters off only: for a solver whose many Newton steps would run too slowly at
#: LLVM's level 0 (the riser: 20 steps, 41-52 ms a solve at level 0, 27-32 ms without it).
FUSION_OFF_OPTIONS = {"xla_cpu_use_fusion_emitters": False}


@functools.cache
def _options_supported() -> bool:
    """Whether this jaxlib accepts :data:`FAST_COMPILE_OPTIONS` (an unknown one is an error)."""
    try:
        jax.jit(jnp.sin, compiler_options=FAST_COMPILE_OPTIONS).lower(1.0).compile()
    except Exception:  # jaxlib without these options: compile with the defaults
        return False
    return True


def _top_level(args) -> bool:
    return all(is_concrete(a) for a in jax.tree_util.tree_leaves(args))


def use_fast(args) -> bool:
    """Whether a call with `args` is compiled with the solvers' options (top level, CPU)."""
    # under `jax.disable_jit()` an ahead-of-time program cannot run (JAX refuses it): the
    # plain `jax.jit` then evaluates the solve op by op, the same answer, slower
    return (
        _top_level(args)
        and not jax.config.jax_disable_jit
        and jax.default_backend() == "cpu"
        and _options_supported()
    )


def _aval(leaf):
    """Shape, dtype and weak type: what a compiled program is specialised on."""
    return jax.api_util.shaped_abstractify(leaf)


class _Program:
    """One of a solver's programs: compiled ahead of time, per configuration, for top-level
    calls on a CPU (with :data:`FAST_COMPILE_OPTIONS`, announced on the `jaxbc.solvers`
    logger), else a plain `jax.jit`. The ahead-of-time cache lets a call from a `custom_jvp`
    rule under an eager `jax.grad` reuse the program a plain call compiled (`jax.jit`'s own
    cache keys on the transformation context too, and would compile it again)."""

    def __init__(self, fun: Callable, static_argnum: int, label: str, options: dict):
        self.static_argnum, self.label = static_argnum, label
        self.fast = jax.jit(fun, static_argnums=static_argnum, compiler_options=options)
        self.plain = jax.jit(fun, static_argnums=static_argnum)
        self.compiled: dict = {}

    def __call__(self, *args):
        if not use_fast(args):
            return self.plain(*args)
        n = self.static_argnum
        static, dynamic = args[n], args[:n] + args[n + 1 :]
        leaves, tree = jax.tree_util.tree_flatten(dynamic)
        key = (static, tree, tuple(map(_aval, leaves)))
        program = self.compiled.get(key)
        if program is None:
            n_cells = static[0] if isinstance(static, tuple) else static
            logger.info(
                "jaxbc.%s for n_cells=%s (first call with this configuration: a few seconds "
                "on a CPU; later calls take milliseconds)",
                self.label,
                n_cells,
            )
            program = self.compiled[key] = self.fast.lower(*args).compile()
        return program(*dynamic)


def implicit_solver(
    forward: Callable,
    factor: Callable,
    finish: Callable,
    static_argnum: int,
    name: str,
    options: dict = FAST_COMPILE_OPTIONS,
    chunk: int = 32,
) -> Callable:
    """A solver compiled as three programs: the solve, its linearisation, the tangents.

    `forward(*args) -> (solution, state)` runs the Newton solve; `factor(state, *args)`
    factors the Jacobian at the converged `state`; `finish(state, factors, *args) ->
    solution` recomputes the solution from `state` with the implicit derivatives attached
    (:func:`~jaxbc._src.solvers.newton.implicit_root` with those factors: the factorisation
    is not traced through the linearisation); `args[static_argnum]` is static (the grid
    size). The returned `solve(*args)` is
    `forward(*args)[0]`, with a :func:`jax.custom_jvp` rule that reuses `forward` (a
    first gradient after a solve compiles no second solve), linearises `finish` at the
    solution in a second program (the factors of the Jacobian the solve returned in
    `state`, the derivatives of the closures: everything but the tangents), in the
    arguments whose tangents are not symbolic zeros only (one program per such set), and
    applies that linear map in a third, small one.
    Top-level calls, also those of an eager `jax.grad` (whose primal values are concrete),
    compile the first two with `options` (a subset of :data:`FAST_COMPILE_OPTIONS`) on a
    CPU. `name` labels the compile note (logged at INFO on `jaxbc.solvers`).

    Under `vmap` the solve maps over the batch in chunks of `chunk` members, each chunk one
    batched Newton loop (:func:`_chunked_vmap`); derivatives are unchanged.
    """

    def insert(static, others):
        return (*others[:static_argnum], static, *others[static_argnum:])

    def linearise(state, *args):
        # the static argument is (n, moving): moving flags the arguments with a nonzero
        # tangent, the only ones linearised (the others are constants of the linear map)
        static, moving = args[static_argnum]
        others = args[:static_argnum] + args[static_argnum + 1 :]
        factors = factor(state, *insert(static, others))

        def finish_of(*varied):
            return finish(state, factors, *insert(static, _merged(others, varied, moving)))

        varied = [arg for arg, m in zip(others, moving, strict=True) if m]
        return jax.linearize(finish_of, *varied)[1]

    solve_program = _Program(forward, static_argnum, f"{name}: compiling the solver", options)
    linear_program = _Program(
        linearise, static_argnum + 1, f"{name}: compiling the solver's derivatives", options
    )

    batched_programs: dict = {}

    def chunked(*args):
        """`solve_program`, whose `vmap` is a map over chunks (:func:`_chunked_vmap`)."""
        if _top_level(args):  # concrete: the ahead-of-time program
            return solve_program(*args)
        static = args[static_argnum]
        program = batched_programs.get(static)
        if program is None:
            program = batched_programs[static] = _chunked_vmap(
                lambda *others: solve_program(*insert(static, others)), chunk
            )
        return program(*args[:static_argnum], *args[static_argnum + 1 :])

    @functools.partial(jax.custom_jvp, nondiff_argnums=(static_argnum,))
    def solve(*args):
        return chunked(*args)[0]

    def solve_jvp(static, primals, tangents):
        args = insert(static, primals)
        leaves = [jax.tree_util.tree_leaves(t, is_leaf=_is_zero) for t in tangents]
        moving = tuple(not all(map(_is_zero, ts)) for ts in leaves)
        varied = [jax.tree_util.tree_map(_instantiate, t, is_leaf=_is_zero)
                  for t, m in zip(tangents, moving, strict=True) if m]  # fmt: skip
        if _top_level(primals):
            solution, state = solve_program(*args)
            linear = linear_program(state, *insert((static, moving), primals))
            return solution, _apply(linear, varied)
        return traced_jvp(static, moving, primals, varied)

    @functools.partial(jax.jit, static_argnums=(0, 1))
    def traced_jvp(static, moving, primals, varied):
        # traced (inside a user's jit or vmap, or a second derivative): the solution and its
        # tangent from `finish` at the root, whose implicit derivatives hold to every order
        # (the forward solve's own derivatives, through Newton's loop, would not)
        args = insert(static, primals)
        state = chunked(*insert(static, jax.lax.stop_gradient(primals)))[1]
        factors = factor(state, *args)

        def finish_of(*moved):
            return finish(state, factors, *insert(static, _merged(primals, moved, moving)))

        at = [arg for arg, m in zip(primals, moving, strict=True) if m]
        return jax.jvp(finish_of, at, varied)

    solve.defjvp(solve_jvp, symbolic_zeros=True)

    return solve


def _merged(base, new, flags) -> list:
    """`base` with the entries where `flags` is set replaced, in order, by those of `new`."""
    it = iter(new)
    return [next(it) if f else b for b, f in zip(base, flags, strict=True)]


def _chunked_vmap(fun: Callable, chunk: int) -> Callable:
    """`fun`, whose `vmap` is `jax.lax.map(fun, batch, batch_size=chunk)` over the batched
    arguments (the others held fixed): a batched `while_loop` runs until its slowest member
    converges and computes every branch of its `cond`s for all members, so one loop over a
    large batch costs more per member than a single solve; a scan over chunks keeps each
    loop short and its data in cache (measured in `benchmarks/batch.py`). Only the solve's
    forward program is wrapped: it is never differentiated (the derivatives are implicit)."""
    wrapped = jax.custom_batching.custom_vmap(fun)

    @wrapped.def_vmap
    def rule(axis_size, in_batched, *args):
        flat, tree = jax.tree_util.tree_flatten(args)
        flags = jax.tree_util.tree_leaves(in_batched)
        batched = [a for a, b in zip(flat, flags, strict=True) if b]

        def one(members):
            return fun(*jax.tree_util.tree_unflatten(tree, _merged(flat, members, flags)))

        out = jax.lax.map(one, batched, batch_size=min(chunk, axis_size))
        return out, jax.tree_util.tree_map(lambda _: True, out)

    return wrapped


def _instantiate(t):
    return np.zeros(t.aval.shape, t.aval.dtype) if _is_zero(t) else t


@jax.jit
def _apply(linear, tangents):
    """A linearisation (a :class:`jax.tree_util.Partial`) applied to tangents: one program."""
    return linear(*tangents)
