"""Domain checks shared by every public function.

Concrete out-of-domain values raise `ValueError` naming the parameter and its range.
Traced values (under `jit`, `vmap` or `grad`) cannot be inspected, so out-of-domain
entries are replaced by NaN instead: a wrong input never yields a plausible finite number.
NaN inputs propagate silently in both modes.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np

__all__ = [
    "as_float",
    "check_arrays",
    "check_broadcast",
    "check_choice",
    "check_number",
    "check_range",
    "UNKNOWN",
    "is_concrete",
    "value_now",
    "is_value",
]


def is_concrete(x) -> bool:
    """True when `x` holds values that can be inspected now (not a JAX tracer)."""
    return not isinstance(x, jax.core.Tracer)


#: :func:`value_now` of a tracer whose value is not known while tracing (under `jit`, `vmap`)
UNKNOWN = object()


def value_now(x):
    """`x` when concrete; a tracer's value when JAX knows it now, else :data:`UNKNOWN`.

    Under an eager `jax.grad` or `jax.jvp` the inputs are tracers whose primal values are
    concrete (`Tracer.to_concrete_value`): the checks can then run in NumPy, raise for a bad
    value as an eager call does, and compile nothing (a JAX comparison on a tracer dispatches
    and compiles a small program the first time)."""
    if not isinstance(x, jax.core.Tracer):
        return x
    get = getattr(x, "to_concrete_value", None)
    v = None if get is None else get()
    return UNKNOWN if v is None or isinstance(v, jax.core.Tracer) else v


def _as_array_like(x):
    """Lists and tuples of numbers as arrays (as NumPy takes them); anything else unchanged."""
    return jnp.asarray(x) if isinstance(x, (list, tuple)) else x


def as_float(*xs):
    """Convert to JAX arrays of a common floating dtype (that of the inputs, never wider).

    Python lists and tuples of numbers are taken as arrays, as NumPy takes them.
    """
    xs = tuple(_as_array_like(x) for x in xs)
    dtype = jnp.result_type(*xs, float)
    if not jnp.issubdtype(dtype, jnp.floating):
        dtype = jnp.result_type(float)
    return tuple(jnp.asarray(x, dtype) for x in xs)


def _describe(lo, hi, lo_open, hi_open) -> str:
    left = "(" if lo_open else "["
    right = ")" if (hi_open or hi == np.inf) else "]"
    hi_s = "inf" if hi == np.inf else f"{hi:g}"
    return f"{left}{lo:g}, {hi_s}{right}"


def is_value(x) -> bool:
    """True for anything but `None` (an optional argument left out).

    Kept for callers written when pytrees were rebuilt through their constructors with JAX's
    placeholders; the pytrees of `jaxbc._src.pytree` no longer are, so no check meets one.
    """
    return x is not None


_REAL = "a real number or an array of real numbers"


def _dtype_kind(name: str, x) -> str:
    """NumPy dtype kind of `x` (a tracer's too); `ValueError` naming `name` for ragged or
    otherwise unconvertible input."""
    if isinstance(x, (jax.Array, jax.core.Tracer, np.ndarray, np.generic)):
        return np.dtype(x.dtype).kind  # not any object with a dtype (`ShapeDtypeStruct`)
    try:
        return np.asarray(x).dtype.kind
    except (ValueError, TypeError) as err:  # ragged lists, objects NumPy cannot convert
        raise ValueError(f"{name} must be {_REAL}; got {x!r} ({err}).") from None


def check_number(name: str, x, *, required: bool = False):
    """Raise `ValueError` unless `x` is a number or an array of real numbers.

    Returns `x` unchanged. A string such as `"0.5"` would otherwise fail deep in NumPy;
    complex numbers and complex arrays (NumPy or JAX, traced included: the dtype is known
    under `jit`) are refused, since every quantity of the model is real. Lists and tuples of
    numbers are accepted, as NumPy accepts them; ragged ones are refused.

    Parameters
    ----------
    name : str
        The parameter's name, for the message.
    x : object
        The value. `None` (an optional argument left out) passes unchanged, unless
        `required`; any other non-numeric object is refused.
    required : bool
        Refuse `None` too (an argument that must carry a value).
    """
    if x is None:
        if required:
            raise ValueError(f"{name} must be {_REAL}; got {x!r}.")
        return x
    kind = _dtype_kind(name, x)
    if kind not in "biuf":
        what = "complex " if kind == "c" else ""
        raise ValueError(f"{name} must be {_REAL}; got {what}{_short(x)}.")
    return x


def _short(x) -> str:
    """`repr` of a value for a message: arrays by dtype and shape, scalars by value."""
    traced = isinstance(x, jax.core.Tracer)
    shape = x.shape if traced else np.shape(x)
    if traced or shape:
        dtype = np.dtype(x.dtype) if hasattr(x, "dtype") else np.asarray(x).dtype
        return f"an array of dtype {dtype}, shape {shape}"
    return repr(x)


def check_broadcast(**named):
    """Raise `ValueError` naming two parameters and their shapes if they do not broadcast.

    `None` values are skipped. Returns the broadcast shape. JAX's own error
    names neither parameter.
    """
    shapes = {n: tuple(np.shape(v)) for n, v in named.items() if is_value(v)}
    try:
        return np.broadcast_shapes(*shapes.values())
    except ValueError:
        pass
    items = list(shapes.items())
    for i, (n1, s1) in enumerate(items):
        for n2, s2 in items[i + 1 :]:
            try:
                np.broadcast_shapes(s1, s2)
            except ValueError:
                raise ValueError(
                    f"{n1} (shape {s1}) and {n2} (shape {s2}) do not broadcast together: give "
                    "scalars, arrays of one shape, or shapes that broadcast as in NumPy."
                ) from None
    raise ValueError(  # pragma: no cover - pairwise compatible shapes always broadcast
        "shapes " + ", ".join(f"{n} {sh}" for n, sh in items) + " do not broadcast together."
    )


def check_arrays(*, optional: tuple[str, ...] = (), **named) -> None:
    """Check the array arguments of a public function: each a real number or array
    (:func:`check_number`; `None` only for the names in `optional`), all broadcasting
    together (:func:`check_broadcast`).

    Raises
    ------
    ValueError
        Naming the first parameter that is not numeric (or `None` where required), or the
        first two whose shapes do not broadcast.
    """
    for name, x in named.items():
        if x is None and name in optional:
            continue
        check_number(name, x, required=True)
    check_broadcast(**named)


def check_range(
    name: str,
    x,
    lo=0.0,
    hi=np.inf,
    *,
    lo_open=False,
    hi_open=False,
    hint: str = "",
    required: bool = False,
):
    """Check `lo <= x <= hi` (open ends as flagged); return `x` with NaN where it fails.

    `hint` is appended to the error message (e.g. which method to use instead). `None`
    passes unchanged unless `required` (see :func:`check_number`). NaN entries pass (they
    propagate).

    Raises
    ------
    ValueError
        If `x` is not numeric, or is concrete and any entry lies outside the range.
    """
    if x is None:
        return check_number(name, x, required=required)
    check_number(name, x)
    x = _as_array_like(x)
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
    """Raise `ValueError` unless `value` is one of `choices` (strings)."""
    if value not in choices:
        raise ValueError(
            f"unknown {name} {value!r}; choose one of: " + ", ".join(map(repr, choices)) + "."
        )
    return value
