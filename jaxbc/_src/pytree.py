"""How jaxbc defines a pytree: a frozen dataclass registered with JAX.

A pytree is validated once, by its constructor (`__init__` and `__post_init__`). JAX rebuilds
pytrees from their leaves in `tree_map`, `vmap`, `jit` and `grad`, with leaves that are not
values (`None`, `object()` sentinels, `ShapeDtypeStruct`, tracers); that rebuilding goes
around the constructor (`object.__new__` and `object.__setattr__`, as equinox does), so the
constructor never sees those placeholders and can refuse every bad value outright.
"""

from __future__ import annotations

import dataclasses

import jax

__all__ = ["pytree"]


def pytree(cls=None, *, meta: tuple[str, ...] = ()):
    """Make `cls` a frozen dataclass registered as a JAX pytree.

    Fields named in `meta` are static (part of the tree structure: hashable, not traced);
    every other field is a leaf (traced, differentiable, vmappable). Use as `@pytree` or
    `@pytree(meta=("name",))`.

    The constructor validates; unflattening does not call it (see the module docstring), so
    a tree rebuilt by JAX holds exactly the leaves JAX gives it.
    """

    def wrap(c):
        c = dataclasses.dataclass(frozen=True)(c)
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
