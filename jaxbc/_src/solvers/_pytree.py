"""Frozen dataclasses registered as JAX pytrees (shared by the solver modules)."""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Sequence

import jax

__all__ = ["pytree_dataclass"]


def pytree_dataclass(data: Sequence[str], meta: Sequence[str] = ()) -> Callable[[type], type]:
    """Class decorator: a frozen dataclass whose ``data`` fields are leaves, ``meta`` static.

    Static fields enter the tree structure, so they must be hashable (they key ``jit``'s cache).
    """

    def wrap(cls: type) -> type:
        cls = dataclasses.dataclass(frozen=True)(cls)
        jax.tree_util.register_dataclass(cls, data_fields=list(data), meta_fields=list(meta))
        return cls

    return wrap
