"""Domain checks shared by every public function.

Concrete out-of-domain values raise ``ValueError`` naming the parameter and its range.
Traced values (under ``jit``, ``vmap`` or ``grad``) cannot be inspected, so out-of-domain
entries are replaced by NaN instead: a wrong input never yields a plausible finite number.
NaN inputs propagate silently in both modes.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np

__all__ = ["as_float", "check_choice", "check_number", "check_range", "is_concrete", "is_value"]


def is_concrete(x) -> bool:
    """True when ``x`` holds values that can be inspected now (not a JAX tracer)."""
    return not isinstance(x, jax.core.Tracer)


def as_float(*xs):
    """Convert to JAX arrays of a common floating dtype (that of the inputs, never wider)."""
    dtype = jnp.result_type(*xs, float)
    if not jnp.issubdtype(dtype, jnp.floating):
        dtype = jnp.result_type(float)
    return tuple(jnp.asarray(x, dtype) for x in xs)


def _describe(lo, hi, lo_open, hi_open) -> str:
    left = "(" if lo_open else "["
    right = ")" if (hi_open or hi == np.inf) else "]"
    hi_s = "inf" if hi == np.inf else f"{hi:g}"
    return f"{left}{lo:g}, {hi_s}{right}"


def _is_placeholder(x) -> bool:
    """True for objects JAX puts in a pytree's leaves that are not values (``None``,
    ``ShapeDtypeStruct``, sentinels): they pass through the checks unchanged."""
    if x is None or isinstance(x, (str, bytes, jax.Array, np.ndarray, np.generic)):
        return x is None
    return not isinstance(x, (int, float, complex, list, tuple))


def is_value(x) -> bool:
    """True for a number or array (traced or not); False for placeholders JAX unflattens with."""
    return x is not None and not _is_placeholder(x)


def check_number(name: str, x):
    """Raise ``ValueError`` unless ``x`` is a number or an array of numbers (or traced).

    Returns ``x`` unchanged. A string such as ``"0.5"`` would otherwise fail deep in NumPy.
    """
    if x is None or not is_concrete(x) or _is_placeholder(x):
        return x
    kind = np.asarray(x).dtype.kind if not isinstance(x, jax.Array) else "f"
    if kind not in "biuf":
        raise ValueError(f"{name} must be a real number or an array of real numbers; got {x!r}.")
    return x


def check_range(name: str, x, lo=0.0, hi=np.inf, *, lo_open=False, hi_open=False, hint: str = ""):
    """Check ``lo <= x <= hi`` (open ends as flagged); return ``x`` with NaN where it fails.

    ``hint`` is appended to the error message (e.g. which method to use instead).

    Raises
    ------
    ValueError
        If ``x`` is not numeric, or is concrete and any entry lies outside the range.
    """
    if x is None or _is_placeholder(x):
        return x
    check_number(name, x)
    bad_lo = (lambda a: a <= lo) if lo_open else (lambda a: a < lo)
    bad_hi = (lambda a: a >= hi) if hi_open else (lambda a: a > hi)
    if is_concrete(x):
        a = np.asarray(x)
        bad = bad_lo(a) | bad_hi(a)
        if np.any(bad):
            first = np.ravel(a[bad] if a.ndim else a)[0].item()
            raise ValueError(
                f"{name} must lie in {_describe(lo, hi, lo_open, hi_open)}; got {first!r}."
                + (f" {hint}" if hint else "")
            )
        if a.dtype.kind == "f":  # in range: no NaN to insert (and no op to compile)
            return jnp.asarray(x)
    x = jnp.asarray(x)
    return jnp.where(bad_lo(x) | bad_hi(x), jnp.nan, x)


def check_choice(name: str, value, choices):
    """Raise ``ValueError`` unless ``value`` is one of ``choices`` (strings)."""
    if value not in choices:
        raise ValueError(
            f"unknown {name} {value!r}; choose one of: " + ", ".join(map(repr, choices)) + "."
        )
    return value
