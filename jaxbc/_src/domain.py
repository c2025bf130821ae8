"""Domain checks shared by every public function.

Concrete out-of-domain values raise `ValueError` naming the parameter and its range.
Traced values (under `jit`, `vmap` or `grad`) cannot be inspected, so out-of-domain
entries are replaced by NaN instead: a wrong input never yields a plausible finite number.
NaN inputs propagate silently in both modes.
"""

from __future__ import annotations

import functools
import inspect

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
    "differs",
    "disagreement",
    "in_float32",
    "is_narrow",
    "UNKNOWN",
    "is_concrete",
    "nan_where",
    "value_now",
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


_ARRAYS = (jax.Array, jax.core.Tracer, np.ndarray, np.generic)


def _is_float_array(x) -> bool:
    return isinstance(x, _ARRAYS) and jnp.issubdtype(x.dtype, jnp.floating)


def is_narrow(dtype) -> bool:
    """True for a floating dtype narrower than float32 (float16, bfloat16, the float8s)."""
    return jnp.issubdtype(dtype, jnp.floating) and jnp.finfo(dtype).bits < 32


def _widen(x):
    return x.astype(np.float32) if _is_float_array(x) and is_narrow(x.dtype) else x


def in_float32(fn=None, *, follow: tuple[str, ...] | None = None):
    """Evaluate a public function in float32 where its floating inputs are narrower (float16,
    bfloat16), and cast its floating results back to the inputs' dtype.

    The methods are written for float32's rounding and wider (evaluated in float16, the
    quadrature gave NaN at `r = 0`), so such inputs are widened (exactly) on entry, every
    check and formula runs in float32, and the floating results, and through the casts the
    gradients, come back in the narrow dtype: the float32 value rounded once. Values beyond
    the narrow dtype's range overflow to `inf` there. Inputs of float32 or wider pass
    unchanged, at the cost of one look at the arguments' leaves.

    Parameters
    ----------
    fn : callable
        The public function (or method: `self`'s leaves, a law's parameters, count).
    follow : tuple of str, optional
        The arguments whose dtype the result follows (default: every argument, as
        :func:`as_float` promotes them); a wall model's value follows `r` alone, and `()`
        keeps the float32 result (a wall model built from a float16 law).
    """

    def wrap(f):
        sig = None if follow is None else inspect.signature(f)

        @functools.wraps(f)
        def inner(*args, **kwargs):
            floats = [x for x in jax.tree_util.tree_leaves((args, kwargs)) if _is_float_array(x)]
            if not any(is_narrow(x.dtype) for x in floats):
                return f(*args, **kwargs)
            if sig is not None:
                given = sig.bind(*args, **kwargs).arguments
                lead = jax.tree_util.tree_leaves([given.get(n) for n in follow])
                floats = [x for x in lead if _is_float_array(x)]
            target = jnp.result_type(*floats) if floats else None
            args, kwargs = jax.tree_util.tree_map(_widen, (args, kwargs))
            out = f(*args, **kwargs)
            if target is None or not is_narrow(target):
                return out
            back = lambda y: y.astype(target) if _is_float_array(y) else y  # noqa: E731
            return jax.tree_util.tree_map(back, out)

        return inner

    return wrap if fn is None else wrap(fn)


def _describe(lo, hi, lo_open, hi_open) -> str:
    """`[lo, hi]` with open ends as flagged: the set :func:`check_range` accepts, so an
    unbounded range that takes `inf` (`mu = inf`, the no-sliding limit) reads `[0, inf]`."""
    left = "(" if lo_open else "["
    right = ")" if hi_open else "]"
    hi_s = "inf" if hi == np.inf else f"{hi:g}"
    return f"{left}{lo:g}, {hi_s}{right}"


_REAL = "a real number or an array of real numbers"


def _dtype_kind(name: str, x) -> str:
    """NumPy dtype kind of `x` (a tracer's too); `ValueError` naming `name` for ragged or
    otherwise unconvertible input."""
    if isinstance(x, _ARRAYS):  # not any object with a dtype (`ShapeDtypeStruct`)
        return _kind_of(np.dtype(x.dtype))
    try:
        return _kind_of(np.asarray(x).dtype)
    except (ValueError, TypeError) as err:  # ragged lists, objects NumPy cannot convert
        raise ValueError(f"{name} must be {_REAL}; got {x!r} ({err}).") from None


def _kind_of(dtype) -> str:
    """NumPy's kind, with `"f"` for ml_dtypes' floats (bfloat16, float8: NumPy's kind `"V"`)."""
    return "f" if jnp.issubdtype(dtype, jnp.floating) else dtype.kind


def check_number(name: str, x, *, required: bool = False):
    """Raise `ValueError` unless `x` is a number or an array of real numbers.

    Returns `x` unchanged. A string such as `"0.5"` would otherwise fail deep in NumPy;
    complex numbers and complex arrays (NumPy or JAX, traced included: the dtype is known
    under `jit`) are refused, since every quantity of the model is real. Every floating dtype
    is real, ml_dtypes' bfloat16 (NumPy kind `"V"`) included. Lists and tuples of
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
    shapes = {n: tuple(np.shape(v)) for n, v in named.items() if v is not None}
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
    known = value_now(x)
    if known is not UNKNOWN:  # concrete, or an eager grad's tracer: checked in NumPy
        a = np.asarray(known)
        bad = bad_lo(a) | bad_hi(a)
        if np.any(bad):
            first = np.ravel(a[bad] if a.ndim else a)[0].item()
            raise ValueError(
                f"{name} must lie in {_describe(lo, hi, lo_open, hi_open)}; got {first!r}."
                + (f" {hint}" if hint else "")
            )
        if _kind_of(a.dtype) == "f":  # in range: no NaN to insert (and no op to compile)
            return x if isinstance(x, jax.core.Tracer) else jnp.asarray(x)
    x = jnp.asarray(x)
    return nan_where(bad_lo(x) | bad_hi(x), x)


#: Units in the last place (of a law parameter's dtype) within which a value given beside a
#: law instance agrees with the instance's own: `k = 3.5 * 0.3 * 1.9` is 1.9949999999999999.
AGREE_ULPS = 4


def _agree_dtype(own_dtype):
    return own_dtype if _kind_of(np.dtype(own_dtype)) == "f" else jnp.result_type(float)


def differs(given, own):
    """`True` where `given` differs from `own` (a law instance's parameter, or its `k`) by
    more than rounding: :data:`AGREE_ULPS` units in the last place of `own`'s floating dtype,
    `given` cast to that dtype. NaN in `given` does not differ (it propagates). Elementwise,
    a JAX boolean array (traced under a transformation)."""
    o = jnp.asarray(own)
    dt = _agree_dtype(o.dtype)
    g, o = jnp.asarray(given).astype(dt), o.astype(dt)
    off = jnp.abs(g - o) > AGREE_ULPS * jnp.finfo(dt).eps * jnp.abs(o)
    return off & (g != o) & ~jnp.isnan(g)


def disagreement(given, own):
    """:func:`differs`, decided now where both values are known (:func:`value_now`:
    concrete, or an eager `grad`'s tracers): `True` if any entry differs, else `False`, in
    NumPy; otherwise the traced mask of :func:`differs`, for :func:`nan_where`."""
    g, o = value_now(given), value_now(own)
    if g is UNKNOWN or o is UNKNOWN:
        return differs(given, own)
    o = np.asarray(o)
    dt = np.dtype(_agree_dtype(o.dtype))
    g, o = np.asarray(g).astype(dt), o.astype(dt)
    with np.errstate(invalid="ignore"):
        off = np.abs(g - o) > AGREE_ULPS * np.finfo(dt).eps * np.abs(o)
    return bool(np.any(off & (g != o) & ~np.isnan(g)))


def nan_where(bad, x):
    """`x` with NaN where `bad`, and NaN derivatives there (of every order).

    Not `jnp.where(bad, nan, x)`: its derivative is 0 where `bad` (a fit that leaves the domain
    would stall with no signal), and its NaN constant is created even where nothing is bad
    (`jax_debug_nans` stops there). `x * sqrt(-1)` makes a NaN only where `bad`.
    """
    return x * jnp.sqrt(jnp.where(bad, -1.0, 1.0))  # weakly typed: x's dtype is kept


def check_choice(name: str, value, choices):
    """Raise `ValueError` unless `value` is one of `choices` (strings)."""
    if value not in choices:
        raise ValueError(
            f"unknown {name} {value!r}; choose one of: " + ", ".join(map(repr, choices)) + "."
        )
    return value
