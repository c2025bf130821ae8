r"""The Johnson–Jackson wall of the solvers: its parameters and its terms in one place.

:class:`Wall` holds one wall's friction, restitution and the way ``phi`` is found (a constant,
or any jaxbc method or wall model, Eq. 41–46); :func:`wall_terms` evaluates the collisional
stress ``S`` (Eq. 30) and the dissipation ``D`` (Eq. 29) on several walls at once. Walls that
differ only in ``mu``, ``e_w`` and ``phi`` (the common case: the same method on both Couette
walls) are evaluated in one vectorised call, so the specularity code is traced and compiled
once per solve, not once per wall. Every solver (Couette, riser) uses these and nothing else.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from typing import Any

import jax
import jax.numpy as jnp

from jaxbc._src.boundary import dissipation_kernel, stress_kernel
from jaxbc._src.collision import k_parameter, law_kind, resolve_law
from jaxbc._src.domain import check_range, is_value
from jaxbc._src.methods.base import as_method, resolve_kinematics
from jaxbc._src.methods.coefficient import phi_prime_in_range, slip_over_root
from jaxbc._src.pytree import pytree
from jaxbc._src.solvers.closures import Material, radial_distribution

__all__ = ["Wall", "check_wall", "stack_walls", "wall_dissipations", "wall_terms"]


@pytree(meta=("spin", "law", "kinematics"))
class Wall:
    """One Johnson–Jackson wall: ``phi`` a constant or from collision physics (Eq. 28–31, 41–46).

    Parameters
    ----------
    mu : float
        Particle–wall friction coefficient ``mu_w >= 0`` (unused with a constant ``phi``).
    e_w : float
        Particle–wall restitution ``0 <= e_w <= 1``: wall dissipation (Eq. 29) and ``k``.
    phi : float, optional
        Constant specularity coefficient ``0 <= phi <= 1`` (as MFiX and OpenFOAM take it by
        default). Given, it is used and ``mu``, ``spin`` and ``law`` are not.
    method : str or jaxbc.methods.Method
        How ``phi`` follows from ``mu`` and ``e_w`` when ``phi`` is not given: a method object
        (:class:`jaxbc.methods.Exact`, :class:`~jaxbc.methods.Fit`, ...) or its name, the same
        ones :func:`jaxbc.effective_specularity` takes; ``"auto"`` picks
        :func:`jaxbc.methods.auto_method` for ``law`` (planar step). Stored as the method
        object, a pytree: its array parameters (``Fit.phi0``) are differentiable.
        ``"constant"`` is a legacy alias that requires ``phi``.
    spin : bool
        Apply the spin correction Eq. 45–46 (static).
    law : {"rigid", "wu"}
        Collision law by name (static).
    kinematics : {"planar", "full"}, optional
        As for :func:`jaxbc.effective_specularity` (static): default the method's own (a wall
        model's, :func:`jaxbc.wall_model`), else ``"planar"``.

    Raises
    ------
    ValueError
        If ``phi`` is given together with a method (other than the default ``"auto"`` or
        ``"constant"``), ``"constant"`` without ``phi``, an unknown method or law, a
        method that does not support the law or kinematics, or a wall model built for another
        wall (``k = 3.5 mu (1 + e_w)`` or ``nu`` differs).
    """

    mu: Any = 0.3
    e_w: Any = 0.9
    phi: Any = None
    method: Any = "auto"
    spin: bool = False
    law: str = "rigid"
    kinematics: str | None = None

    def __post_init__(self):
        # Also runs when JAX unflattens a Wall: then method is already an object (or None).
        if not isinstance(self.law, str):
            raise ValueError(
                f"Wall.law must be a law name ('rigid' or 'wu'); got {self.law!r}. The wall's "
                "mu and e_w are its own fields."
            )
        law = resolve_law(self.law)
        kind = law_kind(law)
        method = self.method
        if self.phi is not None:
            if method is not None and not (isinstance(method, str) and method in _CONSTANT):
                raise ValueError(
                    f"Wall: a constant phi conflicts with method={method!r}; give phi (constant "
                    "specularity) or a method to compute it, not both."
                )
            method = None
        elif isinstance(method, str) and method == "constant":
            raise ValueError("Wall: method='constant' needs phi (the constant specularity).")
        elif method is not None:
            kinematics = resolve_kinematics(method, self.kinematics)
            method = as_method(method, kind, kinematics)
            if is_value(self.mu) and is_value(self.e_w):  # not when JAX unflattens placeholders
                method.check_wall(law, k_parameter(self.mu, self.e_w), True)
            object.__setattr__(self, "kinematics", kinematics)
        object.__setattr__(self, "method", method)


_CONSTANT = ("auto", "constant")


def check_wall(name: str, wall: Wall) -> None:
    """Raise ``ValueError`` for a concrete ``mu``, ``e_w``, ``phi`` or ``k`` out of range.

    ``k = 3.5 mu (1 + e_w)`` is checked against the wall's method (``Fit`` to 10, ...); under
    ``jit`` such a wall gives NaN wall terms (and a failed solve), never a finite stress.
    """
    check_range(f"{name}.mu", wall.mu, 0.0)
    check_range(f"{name}.e_w", wall.e_w, 0.0, 1.0)
    if wall.phi is not None:
        check_range(f"{name}.phi", wall.phi, 0.0, 1.0)
        return
    kind = law_kind(resolve_law(wall.law))
    lo, hi = wall.method.k_range(kind)
    check_range(
        f"{name}: k = 3.5 mu (1 + e_w)", k_parameter(wall.mu, wall.e_w), lo, hi,
        hi_open=wall.method.k_hi_open,
        hint=f"That is the range of method {wall.method.name!r} for law {kind!r}; outside it "
        f"use {wall.method.instead}.",
    )  # fmt: skip


def stack_walls(walls: Sequence[Wall]) -> Wall | None:
    """One :class:`Wall` with ``mu``, ``e_w``, ``phi`` stacked along a first axis, or ``None``.

    Possible when the walls share their static fields and their method (the same object, or
    one without array parameters): then one evaluation serves them all.
    """
    first = walls[0]
    if len(walls) == 1:
        return first
    tree = jax.tree_util.tree_structure(first)
    mine = jax.tree_util.tree_leaves(first.method)
    for w in walls[1:]:
        if jax.tree_util.tree_structure(w) != tree:
            return None
        if any(a is not b for a, b in zip(jax.tree_util.tree_leaves(w.method), mine, strict=True)):
            return None

    def stack(name):
        values = [getattr(w, name) for w in walls]
        return None if values[0] is None else jnp.stack([jnp.asarray(v) for v in values])

    return dataclasses.replace(first, mu=stack("mu"), e_w=stack("e_w"), phi=stack("phi"))


def _contact(alpha, mat: Material):
    return alpha * radial_distribution(alpha, mat) / mat.alpha_max


def _stress(wall: Wall, u_slip, theta, alpha, dudn, mat: Material):
    """``S`` (Eq. 30) without the public functions' checks: the solver validated its inputs
    once, and ``alpha``, ``Theta`` come from unknowns that keep them in range."""
    if wall.phi is not None:
        phi_u = wall.phi * u_slip
    else:
        u = u_slip - 0.25 * mat.d_p * dudn if wall.spin else u_slip  # Eq. 45-46
        r = slip_over_root(u, theta)
        k = k_parameter(wall.mu, wall.e_w)
        phi_u = phi_prime_in_range(wall.method, r, k, resolve_law(wall.law), wall.kinematics) * u
    return stress_kernel(phi_u, theta, _contact(alpha, mat), mat.rho_p)


def _dissipation(wall: Wall, theta, alpha, mat: Material):
    return dissipation_kernel(theta, _contact(alpha, mat), mat.rho_p, wall.e_w)


def wall_terms(walls: Sequence[Wall], u_slip, theta, alpha, dudn, mat: Material):
    """``(S, D)`` on each wall (Eq. 30, 29): arrays of shape ``(len(walls),)``.

    ``u_slip``, ``theta``, ``alpha`` are the wall-face values and ``dudn`` the slip gradient
    into the flow (used only by the spin correction), one entry per wall.
    """
    stacked = stack_walls(walls)
    if stacked is not None:
        return (
            _stress(stacked, u_slip, theta, alpha, dudn, mat),
            _dissipation(stacked, theta, alpha, mat),
        )
    s = [_stress(w, u_slip[i], theta[i], alpha[i], dudn[i], mat) for i, w in enumerate(walls)]
    d = [_dissipation(w, theta[i], alpha[i], mat) for i, w in enumerate(walls)]
    return jnp.stack(s), jnp.stack(d)


def wall_dissipations(walls: Sequence[Wall], theta, alpha, mat: Material):
    """``D`` (Eq. 29) on each wall, along the last axis of ``theta`` and ``alpha``."""
    return jnp.stack(
        [_dissipation(w, theta[..., i], alpha[..., i], mat) for i, w in enumerate(walls)],
        axis=-1,
    )
