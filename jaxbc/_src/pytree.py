"""How jaxbc defines a pytree: a frozen dataclass registered with JAX.

A pytree is validated once, by its constructor (`__init__` and `__post_init__`). JAX rebuilds
pytrees from their leaves in `tree_map`, `vmap`, `jit` and `grad`, with leaves that are not
values (`None`, `object()` sentinels, `ShapeDtypeStruct`, tracers); that rebuilding goes
around the constructor (`object.__new__` and `object.__setattr__`, as equinox does), so the
constructor never sees those placeholders and can refuse every bad value outright.

Equality and hashing are by value (:func:`value_key`), so that a concrete law, method or wall
model can be a static argument of `jax.jit` (an equal one reuses the compiled program) and a
pickled one compares equal to its original. A pytree with traced leaves has no value yet: it
raises `TypeError` when compared or hashed.
"""

from __future__ import annotations

import dataclasses

import jax
import numpy as np

__all__ = ["pytree", "value_key"]


def _leaf_key(leaf):
    """`(dtype, shape, bytes, weak_type)` of a concrete leaf: its value as `jit` would bake
    it in (a weakly typed leaf promotes differently); the leaf itself if it is no number."""
    if isinstance(leaf, jax.core.Tracer):
        raise TypeError(
            "a jaxbc pytree with traced leaves (inside jit, vmap or grad) has no value to "
            "compare or hash: pass a concrete one as a static argument, or pass it as an "
            "ordinary (traced) argument."
        )
    if jax.dtypes.issubdtype(getattr(leaf, "dtype", None), jax.dtypes.prng_key):
        # a typed random key (`MonteCarlo.key`): its impl and bits
        return (str(leaf.dtype), leaf.shape, np.asarray(jax.random.key_data(leaf)).tobytes())
    a = np.asarray(leaf)
    if a.dtype == object:
        return ("object", leaf)
    weak = getattr(leaf, "weak_type", isinstance(leaf, (bool, int, float, complex)))
    return (a.dtype, a.shape, a.tobytes(), bool(weak))


def value_key(obj) -> tuple:
    """The value of a pytree, hashable: its type, tree structure (static fields included) and
    each leaf's dtype, shape, bits and weak type.

    Two pytrees are equal when their keys are: NaN equals NaN and `0.0` differs from `-0.0`
    (bits, not arithmetic), and leaves of different dtypes differ, as `jit` tells them apart.

    Raises
    ------
    TypeError
        For a pytree with traced leaves (no value while tracing).
    """
    leaves, treedef = jax.tree_util.tree_flatten(obj)
    return type(obj), treedef, tuple(_leaf_key(x) for x in leaves)


def _eq(self, other):
    if type(other) is not type(self):
        return NotImplemented
    return self is other or value_key(self) == value_key(other)


def _hash(self):
    return hash(value_key(self))


def pytree(cls=None, *, meta: tuple[str, ...] = ()):
    """Make `cls` a frozen dataclass registered as a JAX pytree.

    Fields named in `meta` are static (part of the tree structure: hashable, not traced);
    every other field is a leaf (traced, differentiable, vmappable). Use as `@pytree` or
    `@pytree(meta=("name",))`. Instances compare and hash by value (:func:`value_key`).

    The constructor validates; unflattening does not call it (see the module docstring), so
    a tree rebuilt by JAX holds exactly the leaves JAX gives it.
    """

    def wrap(c):
        c = dataclasses.dataclass(frozen=True, eq=False)(c)
        c.__eq__, c.__hash__ = _eq, _hash  # by value (value_key), not field by field
        names = [f.name for f in dataclasses.fields(c)]
        unknown = set(meta) - set(names)
        if unknown:
            raise TypeError(f"meta names no field of {c.__name__}: {sorted(unknown)}")
        data = tuple(n for n in names if n not in meta)
        static = tuple(n for n in names if n in meta)
        keys = tuple(jax.tree_util.GetAttrKey(n) for n in data)

        def flatten_with_keys(obj):
            leaves = tuple((k, getattr(obj, n)) for k, n in zip(keys, data, strict=True))
            return leaves, tuple(getattr(obj, n) for n in static)

        def flatten(obj):
            return tuple(getattr(obj, n) for n in data), tuple(getattr(obj, n) for n in static)

        def unflatten(aux, leaves):
            obj = object.__new__(c)  # no __init__/__post_init__: validated at construction
            for n, v in zip(data, leaves, strict=True):
                object.__setattr__(obj, n, v)
            for n, v in zip(static, aux, strict=True):
                object.__setattr__(obj, n, v)
            return obj

        jax.tree_util.register_pytree_with_keys(c, flatten_with_keys, unflatten, flatten)
        return c

    return wrap if cls is None else wrap(cls)
