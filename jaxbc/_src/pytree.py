"""How jaxbc defines a pytree: a frozen dataclass registered with JAX."""

from __future__ import annotations

import dataclasses

import jax

__all__ = ["pytree"]


def pytree(cls=None, *, meta: tuple[str, ...] = ()):
    """Make `cls` a frozen dataclass registered as a JAX pytree.

    Fields named in `meta` are static (part of the tree structure: hashable, not traced);
    every other field is a leaf (traced, differentiable, vmappable). Use as `@pytree` or
    `@pytree(meta=("name",))`.
    """

    def wrap(c):
        c = dataclasses.dataclass(frozen=True)(c)
        names = [f.name for f in dataclasses.fields(c)]
        data = [n for n in names if n not in meta]
        jax.tree_util.register_dataclass(c, data_fields=data, meta_fields=list(meta))
        return c

    return wrap if cls is None else wrap(cls)
