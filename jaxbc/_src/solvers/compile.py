r"""How the solvers are compiled: XLA options for a fast first call, and a note on stderr.

A solve is one XLA program (a Newton loop around a banded Jacobian of the discrete equations);
on a CPU its compilation, not its run, is what a user waits for. :func:`solver_jit` compiles a
solver's top-level calls with XLA:CPU options that cut it by 2-3x (measured on the Couette
solve, 200 cells: 5.9 s -> 2.4 s on 2 cores) for about twice the run time of a converged solve
(9 -> 18 ms): the fusion emitters off and LLVM's optimisation level 0. Calls inside a user's
own ``jit``, ``vmap`` or ``grad`` are compiled by that transformation with XLA's defaults (the
way to get the fastest runs for many solves). On other backends, or a jaxlib that lacks the
options, nothing changes.

:func:`announce` prints one line on stderr before the first top-level call of a configuration,
which must compile for seconds.
"""

from __future__ import annotations

import functools
import sys
from collections.abc import Callable

import jax
import jax.numpy as jnp

from jaxbc._src.domain import is_concrete

__all__ = ["FAST_COMPILE_OPTIONS", "announce", "solver_jit"]

#: XLA:CPU options for the solvers' top-level calls (see the module).
FAST_COMPILE_OPTIONS = {"xla_cpu_use_fusion_emitters": False, "xla_backend_optimization_level": 0}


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


def solver_jit(fun: Callable, static_argnums: tuple[int, ...]) -> Callable:
    """``jax.jit(fun)``, with :data:`FAST_COMPILE_OPTIONS` for top-level calls on a CPU."""
    fast = jax.jit(fun, static_argnums=static_argnums, compiler_options=FAST_COMPILE_OPTIONS)
    plain = jax.jit(fun, static_argnums=static_argnums)

    @functools.wraps(fun)
    def call(*args):
        use_fast = _top_level(args) and jax.default_backend() == "cpu" and _options_supported()
        return (fast if use_fast else plain)(*args)

    return call


_ANNOUNCED: set = set()


def announce(solver: str, n_cells: int, args) -> None:
    """One line on stderr before a top-level solve that must compile (seconds on a CPU)."""
    if not _top_level(args):
        return  # inside an outer transformation: its compilation is the caller's
    key = (solver, n_cells, jax.tree_util.tree_structure(args))
    if key not in _ANNOUNCED:
        _ANNOUNCED.add(key)
        print(
            f"jaxbc.{solver}: compiling the solver for n_cells={n_cells} (first call with this "
            "configuration: a few seconds on a CPU; later calls take milliseconds)",
            file=sys.stderr,
        )
