"""Batched solves: a leading axis on any field of a scene's inputs, solved in one program.

A scene's inputs (flow, material, gas, walls: dataclasses or named tuples) are pytrees whose
fields are scalars for one solve. Give any of those fields an array
(`Wall(mu=jnp.linspace(0.1, 0.6, 256))`), or several arrays that broadcast together, and the
solve is batched: the fields are broadcast to one batch shape and the solve is `vmap`-ed over
it, which the solvers' forward program maps in chunks (`compile._chunked_vmap`: each chunk one
batched Newton loop, so one slow member holds up only its chunk). Every output has the batch
shape in front; a member that fails is flagged in its own `result` and `converged` (NaN
fields), the others are unaffected.

Only the direct fields of the inputs are read for the batch shape: a field that is itself a
pytree (a wall's law or wall model, whose tables are arrays) is passed whole to every member.
A :class:`~jaxbc._src.solvers.driver.Solution` among the inputs (a start) is batched when its
`converged` has the batch shape, else shared.
"""

from __future__ import annotations

import copy
import dataclasses
import math
from collections.abc import Callable
from typing import Any

import jax
import jax.numpy as jnp
import numpy as np

__all__ = ["batch_shape", "solve_batched"]


def _is_number(v) -> bool:
    return (
        v is not None
        and not isinstance(v, (bool, str))
        and (isinstance(v, (int, float, np.number, np.ndarray)) or isinstance(v, jax.Array))
    )


def _fields(obj) -> list[str]:
    """The direct numeric fields of a dataclass or named-tuple input (a scene's flow,
    material, wall)."""
    if isinstance(obj, tuple) and hasattr(obj, "_fields"):
        names = obj._fields
    elif dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        names = [f.name for f in dataclasses.fields(obj)]
    else:
        return []
    return [n for n in names if _is_number(getattr(obj, n))]


def _is_solution(obj) -> bool:
    return dataclasses.is_dataclass(obj) and hasattr(obj, "converged") and hasattr(obj, "result")


def batch_shape(inputs: tuple) -> tuple[int, ...]:
    """The broadcast shape of the direct numeric fields of `inputs` (`()`: one solve).

    Raises
    ------
    ValueError
        If the fields' shapes do not broadcast together, naming them.
    """
    shapes = {}
    for obj in inputs:
        if _is_solution(obj):
            continue
        for name in _fields(obj):
            shape = np.shape(getattr(obj, name))
            if shape:
                shapes[f"{type(obj).__name__}.{name}"] = shape
    try:
        return tuple(np.broadcast_shapes(*shapes.values())) if shapes else ()
    except ValueError:
        raise ValueError(
            "the batched fields' shapes do not broadcast together: "
            + ", ".join(f"{k} {v}" for k, v in shapes.items())
            + "; give every batched field the same leading shape (or one that broadcasts)."
        ) from None


def _with(obj, **changes):
    """`obj` with fields changed, around its constructor (which would check the values again,
    or refuse an axis spec): as JAX rebuilds pytrees (`jaxbc._src.pytree`)."""
    if isinstance(obj, tuple):
        return obj._replace(**changes)
    new = copy.copy(obj)
    for k, v in changes.items():
        object.__setattr__(new, k, v)
    return new


def _flatten(inputs: tuple, shape: tuple[int, ...]):
    """`(inputs with one flat batch axis, in_axes)` for `jax.vmap`."""
    size = math.prod(shape)
    flat, axes = [], []
    for obj in inputs:
        if _is_solution(obj):
            mapped = np.shape(obj.converged) == shape
            lead = len(shape)
            if mapped:
                obj = jax.tree_util.tree_map(
                    lambda a, lead=lead: jnp.reshape(a, (size, *np.shape(a)[lead:])), obj
                )
            flat.append(obj)
            axes.append(0 if mapped else None)
            continue
        names = _fields(obj)
        if not names:
            flat.append(obj)
            axes.append(None)
            continue
        batched = {
            n: jnp.reshape(jnp.broadcast_to(getattr(obj, n), shape), (size,))
            for n in names
            if np.shape(getattr(obj, n))
        }
        flat.append(_with(obj, **batched) if batched else obj)
        # in_axes: 0 on the batched fields, None on every other leaf
        ax = jax.tree_util.tree_map(lambda _: None, obj)
        axes.append(_with(ax, **dict.fromkeys(batched, 0)) if batched else None)
    return tuple(flat), tuple(axes)


def solve_batched(run: Callable[[tuple], Any], inputs: tuple, shape: tuple[int, ...]) -> Any:
    """`run(inputs)` (one solve of single inputs) for every member of the batch of `inputs`
    (:func:`batch_shape` `shape`): one `vmap` over the flattened batch, the outputs reshaped
    to `shape` in front."""
    flat, axes = _flatten(inputs, shape)
    out = jax.vmap(run, in_axes=(axes,))(flat)
    return jax.tree_util.tree_map(lambda a: jnp.reshape(a, (*shape, *np.shape(a)[1:])), out)
