"""Tangents in the `custom_jvp` rules defined with `symbolic_zeros=True`.

Such a rule receives `jax.custom_derivatives.SymbolicZero` for an input that carries no
tangent; the rules test for it to skip the derivatives nobody asked for.
"""

from __future__ import annotations

from jax.custom_derivatives import SymbolicZero

__all__ = ["is_zero"]


def is_zero(t) -> bool:
    """True for a symbolic zero tangent (an input of a `custom_jvp` rule that does not move)."""
    return isinstance(t, SymbolicZero)
