r"""The outcome of a solve: the result codes with their messages, and the one error class.

A Newton solve ends with an integer :class:`RESULTS` code (as diffrax and optimistix report
theirs), never an exception inside the iteration; the driver
(:mod:`jaxbc._src.solvers.driver`) decides whether to raise (:func:`raise_on_failure`:
eagerly, or by a runtime check inside a compiled program) or to flag. Shared by
:mod:`jaxbc._src.solvers.newton` (which re-exports it) and every scene.
"""

from __future__ import annotations

import enum
from typing import Any

import jax
import jax.numpy as jnp
import numpy as np

from jaxbc._src.domain import is_concrete

__all__ = [
    "RESULTS",
    "ConvergenceError",
    "flag_nonfinite",
    "raise_on_failure",
    "result_message",
]


class RESULTS(enum.IntEnum):
    """Outcome of a Newton solve (stored as an `int32` array), each code with its `message`.

    An :class:`enum.IntEnum`: `RESULTS(code)` looks a stored code up, e.g.
    `RESULTS(int(solution.result))`; `RESULTS.max_steps_reached.message` (or
    :func:`result_message`) explains it.

    Parameters
    ----------
    value : int
        A code: 0 `successful`, 1 `max_steps_reached`, 2 `line_search_failed`,
        3 `nonfinite`.

    Raises
    ------
    ValueError
        If `value` is not one of the codes.
    """

    #: `max |F| <= tol` (with a rounding-error bound: every `|F_i| <= tol + noise_i`).
    successful = 0
    #: `max_steps` iterations (accepted or rejected steps) without reaching `tol`.
    max_steps_reached = 1
    #: `max_rejections` consecutive steps rejected: no decrease of `|F|` even with strong
    #: pseudo-time damping (a local minimum of `|F|` or a singular Jacobian).
    line_search_failed = 2
    #: `F` is not finite at the initial guess (NaN or infinite inputs, a guess outside the
    #: domain of `F`; the solvers also start at NaN for traced inputs out of their domain),
    #: or a converged solve's unknowns or outputs are not finite (inputs so large that the
    #: profiles in SI units overflow: :func:`flag_nonfinite`).
    nonfinite = 3

    @property
    def message(self) -> str:
        """A one-line explanation of the code."""
        return _MESSAGES[self]


_MESSAGES = {
    RESULTS.successful: "converged",
    RESULTS.max_steps_reached: "the iteration limit was reached before the tolerance",
    RESULTS.line_search_failed: "the line search failed repeatedly (no decrease of the residual"
    " even with strong pseudo-time damping)",
    RESULTS.nonfinite: "the residual is not finite at the initial guess, or the solution"
    " overflows (an input so large that a profile or wall value is not finite)",
}


def result_message(code: Any) -> str:
    """`"name (explanation)"` for a result code (an int or a concrete scalar array).

    Parameters
    ----------
    code : int or array_like
        A :class:`RESULTS` value.

    Returns
    -------
    str
        Its name and a one-line explanation (`RESULTS(code).message`).

    Raises
    ------
    ValueError
        If `code` is not a :class:`RESULTS` value.
    """
    result = RESULTS(int(code))
    return f"{result.name} ({result.message})"


def flag_nonfinite(result: jax.Array, values: Any) -> jax.Array:
    """`result`, with `successful` turned into `nonfinite` where `values` are not all finite.

    A converged solution has finite profiles: a solve whose unknowns converged but whose
    outputs overflow (a `wall_speed` of `1e300` squared in `theta`) is not a success.

    Parameters
    ----------
    result : jax.Array
        A :class:`RESULTS` code (any integer or floating dtype, shape `()`).
    values : pytree of jax.Array
        The solve's unknowns and every output computed from them.

    Returns
    -------
    jax.Array
        The code, same dtype as `result`.
    """
    finite = jnp.all(
        jnp.stack([jnp.all(jnp.isfinite(v)) for v in jax.tree_util.tree_leaves(values)])
    )
    flagged = (result == RESULTS.successful) & ~finite
    return jnp.where(flagged, RESULTS.nonfinite, result).astype(result.dtype)


class ConvergenceError(RuntimeError):
    """Raised with `throw=True` (the default) when a solve does not converge.

    Eagerly it is raised by the solve itself. Under `jit` or `vmap` the check runs inside
    the compiled program and this error is raised there; JAX reports it as a
    `jax.errors.JaxRuntimeError` whose text holds this one's message (the result code and
    "pass throw=False").

    Parameters
    ----------
    message : str
        What failed: the scene, the :class:`RESULTS` code and its explanation.
    result : RESULTS
        Why (the first failing code of a batch).
    solution : Solution or None
        The flagged, NaN-filled solution (`None` when raised inside a compiled program).
    scene : str or None
        The scene's name (`"couette"`, `"riser"`, `"duct"`: its `Problem.name`), so one
        `except ConvergenceError` can tell the scenes apart; `None` when not given.

    Attributes
    ----------
    result : RESULTS
        As given.
    solution : Solution or None
        As given.
    scene : str or None
        As given.
    """

    def __init__(self, message: str, result: RESULTS, solution: Any = None,
                 scene: str | None = None):  # fmt: skip
        super().__init__(message)
        self.result = result
        self.solution = solution
        self.scene = scene


def _failure_message(what, codes, iterations, residual, tol, hint="") -> tuple[str, RESULTS] | None:
    codes = np.asarray(codes)
    failed = codes != RESULTS.successful
    if not np.any(failed):
        return None
    code = RESULTS(int(codes[failed].flat[0]))
    return (
        f"{what} did not converge: {result_message(code)}; "
        f"{int(np.max(iterations))} Newton iterations, max scaled residual "
        f"{np.max(np.asarray(residual)):.3e} (tol {float(np.max(tol)):g}). Pass "
        "throw=False to get the flagged solution instead." + (f" {hint}" if hint else ""),
        code,
    )


def raise_on_failure(
    solution: Any,
    tol: Any,
    error: type[Exception] = ConvergenceError,
    what: str = "solve",
    hint: str = "",
    scene: str | None = None,
) -> None:
    """Raise `error(message, code, solution, scene)` if any entry of `solution.result` failed.

    A concrete `solution` is checked now. A traced one (under `jit`, `vmap`, `grad`) gets
    a runtime check: a :func:`jax.debug.callback` that raises `error(message, code)` when
    the program runs (JAX wraps it in a `JaxRuntimeError` carrying the message).

    Parameters
    ----------
    solution : Solution
        Has `result`, `iterations` and `residual`.
    tol : float or array_like
        The tolerance of the solve (quoted in the message).
    error : type
        The exception class, :class:`ConvergenceError` or a subclass.
    what : str
        Names the solve in the message ("riser solve").
    hint : str
        Appended to the message (the scene's documented range that converges).
    scene : str, optional
        The scene's name, carried by the error (`ConvergenceError.scene`).

    Raises
    ------
    ConvergenceError
        (`error`) when a concrete `result` is not `successful`.
    """
    fields = (solution.result, solution.iterations, solution.residual, tol)
    if all(map(is_concrete, fields)):
        failed = _failure_message(what, *fields, hint)
        if failed is not None:
            raise error(*failed, solution, scene=scene)
        return

    def check(*values):
        failed = _failure_message(what, *values, hint)
        if failed is not None:
            raise error(*failed, scene=scene)

    jax.debug.callback(check, *(jax.lax.stop_gradient(f) for f in fields))
