r"""The Johnson–Jackson wall of the solvers: its parameters and its terms in one place.

:class:`Wall` holds one wall's friction, restitution and the way `phi` is found (a constant,
or any jaxbc method or wall model, Eq. 41–46); :func:`wall_terms` evaluates the collisional
stress `S` (Eq. 30) and the dissipation `D` (Eq. 29) on several walls at once. Walls that
differ only in `mu`, `e_w` and `phi` (the common case: the same method on both Couette
walls) are evaluated in one vectorised call, and walls whose methods differ only in their array
parameters (a wall model on both walls, cast separately; two `Fit(phi0=...)`) in one call under
`vmap`, so the specularity code is traced and compiled once per solve, not once per wall;
`phi'` and its derivative come from one pass of the method
(:func:`jaxbc._src.methods.evaluation.phi_prime_in_range`), and the contact factor is computed
once for `S` and `D`. Every solver (Couette, riser) uses these and nothing else.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from typing import Any, NamedTuple

import jax
import jax.numpy as jnp
import numpy as np

from jaxbc._src.boundary import dissipation_kernel, stress_kernel
from jaxbc._src.collision import k_parameter, law_kind, resolve_law
from jaxbc._src.domain import UNKNOWN, is_concrete, value_now
from jaxbc._src.domain import _describe as _range
from jaxbc._src.kinematics import Kinematics
from jaxbc._src.methods.base import as_method
from jaxbc._src.methods.coefficient import slip_over_root
from jaxbc._src.methods.evaluation import phi_prime_in_range, resolve_kinematics
from jaxbc._src.pytree import pytree
from jaxbc._src.solvers.closures import Material, contact_factor

__all__ = [
    "check_arguments",
    "REQUIRED",
    "Spec",
    "Wall",
    "check_specs",
    "check_wall",
    "control_specs",
    "material_specs",
    "ratio",
    "stack_walls",
    "wall_dissipations",
    "wall_specularities",
    "wall_terms",
    "wall_specs",
]


class _Required:
    """The default of a field the user must give (shown as `<required>` in the signature)."""

    def __repr__(self) -> str:
        return "<required>"


#: Placeholder default of :class:`Wall`'s `mu` and `e_w`: omitting them raises `ValueError`.
REQUIRED = _Required()


@pytree(meta=("spin", "law", "kinematics"))
class Wall:
    """One Johnson–Jackson wall: `phi` a constant or from collision physics (Eq. 28–31, 41–46).

    A wall's physics is the user's to state: `e_w` is always required, `mu` unless a constant
    `phi` is given (there is no default wall).

    Parameters
    ----------
    mu : float
        Particle–wall friction coefficient `mu_w >= 0`, required unless `phi` is given (then
        unused, and stored as `None` when omitted or `None`).
    e_w : float
        Particle–wall restitution `0 <= e_w <= 1` (required, not `None`): wall dissipation
        (Eq. 29) and `k = 3.5 mu (1 + e_w)`.
    phi : float, optional
        Constant specularity coefficient `0 <= phi <= 1` (as MFiX and OpenFOAM take it by
        default). Given, it is used and `mu`, `spin` and `law` are not.
    method : str or jaxbc.methods.Method
        How `phi` follows from `mu` and `e_w` when `phi` is not given: a method object
        (:class:`jaxbc.methods.Exact`, :class:`~jaxbc.methods.Fit`, ...) or its name, the same
        ones :func:`jaxbc.effective_specularity` takes; `"auto"` picks
        :func:`jaxbc.methods.auto_method` for `law` (planar step). Stored as the method
        object, a pytree: its array parameters (`Fit.phi0`) are differentiable.
        `"constant"` is a legacy alias that requires `phi`.
    spin : bool
        Apply the spin correction Eq. 45–46 (static).
    law : {"rigid", "wu"}
        Collision law by name (static).
    kinematics : {"planar", "full"}, optional
        As for :func:`jaxbc.effective_specularity` (static): default the method's own (a wall
        model's, :func:`jaxbc.wall_model`), else `"planar"`.

    Raises
    ------
    ValueError
        If `e_w` is omitted or `None`, or `mu` (omitted or `None`) without `phi`; if `phi`
        is given together with a method (other than the default `"auto"` or `"constant"`),
        `"constant"` without `phi`, an unknown method or law, a method that does not support
        the law or kinematics, or a wall model built for another wall (`k = 3.5 mu (1 + e_w)`
        or `nu` differs).
    """

    mu: Any = REQUIRED
    e_w: Any = REQUIRED
    phi: Any = None
    method: Any = "auto"
    spin: bool = False
    law: str = "rigid"
    kinematics: Kinematics | None = None

    def __post_init__(self):
        # Also runs in dataclasses.replace (stack_walls): method is then an object (or None).
        if not isinstance(self.law, str):
            raise ValueError(
                f"Wall.law must be a law name ('rigid' or 'wu'); got {self.law!r}. The wall's "
                "mu and e_w are its own fields."
            )
        if self.e_w is REQUIRED or self.e_w is None:
            raise ValueError(
                "Wall: e_w (the particle–wall restitution coefficient, 0 <= e_w <= 1) is "
                "required; there is no default wall."
            )
        if self.phi is None and isinstance(self.method, str) and self.method == "constant":
            raise ValueError("Wall: method='constant' needs phi (the constant specularity).")
        if self.mu is REQUIRED or self.mu is None:
            if self.phi is None:
                raise ValueError(
                    "Wall: mu (the particle–wall friction coefficient, mu >= 0) is required "
                    "unless a constant phi is given; there is no default wall."
                )
            object.__setattr__(self, "mu", None)  # unused with a constant phi
        for name in ("mu", "e_w", "phi"):
            _check_real(f"Wall.{name}", getattr(self, name))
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
        elif method is not None:
            kinematics = resolve_kinematics(method, self.kinematics)
            method = as_method(method, kind, kinematics)
            method.check_wall(_k_now(self.mu, self.e_w), law, True)
            object.__setattr__(self, "kinematics", kinematics)
        object.__setattr__(self, "method", method)


_CONSTANT = ("auto", "constant")


def _k_now(mu, e_w):
    """`k` (Eq. 15) for the wall's check: in NumPy when both values are known now (concrete,
    or under an eager `grad`; an eager JAX product compiles a small program the first time);
    `inf` for a huge `mu` is checked."""
    mu_now, e_w_now = value_now(mu), value_now(e_w)
    if mu_now is not UNKNOWN and e_w_now is not UNKNOWN and not isinstance(mu, list | tuple):
        with np.errstate(over="ignore", invalid="ignore"):
            return k_parameter(np.asarray(mu_now), np.asarray(e_w_now))
    return k_parameter(mu, e_w)


def cast_leaves(tree: Any, dtype: Any) -> Any:
    """Every leaf of `tree` a JAX array of `dtype`: the solvers' inputs share one compiled
    program whether given as Python floats or arrays. Concrete leaves are converted in NumPy
    (a JAX conversion of a weakly typed array compiles a small program the first time)."""

    def one(a):
        if is_concrete(a):
            return jnp.asarray(np.asarray(a, dtype))
        return jnp.asarray(a, dtype)

    return jax.tree_util.tree_map(one, tree)


class Spec(NamedTuple):
    """One input of a solver (a scalar, or a batch of them) and its domain
    `lo <= value <= hi` (ends open as flagged).

    `lo` and `hi` may be inputs themselves (`alpha_mean < alpha_max`); `value` may be a
    callable of no arguments, evaluated only once the inputs it uses have passed (a ratio).
    """

    name: str
    value: Any
    lo: Any = 0.0
    hi: Any = np.inf
    lo_open: bool = False
    hi_open: bool = False
    hint: str = ""
    #: refuse an array (a Newton control); other inputs may carry a batch
    scalar: bool = False


def _check_real(name: str, x) -> None:
    """Raise `ValueError` for a concrete `x` that is not real numbers (`None` and tracers
    pass: they are checked where the value is needed)."""
    if x is None or not is_concrete(x):
        return
    if isinstance(x, list | tuple):
        raise ValueError(f"{name} must be a real number or an array; got {x!r}.")
    try:
        kind = np.asarray(x).dtype.kind
    except (TypeError, ValueError):  # ragged lists
        kind = "O"
    if isinstance(x, bool | np.bool_) or kind not in "iuf":
        raise ValueError(f"{name} must be a real number; got {x!r}.")


def _describe(spec: Spec) -> str:
    lo, hi = float(np.asarray(spec.lo)), float(np.asarray(spec.hi))
    left = "(" if spec.lo_open or lo == -np.inf else "["
    right = ")" if spec.hi_open or hi == np.inf else "]"
    return f"a finite real number in {left}{lo:g}, {hi:g}{right}"


def check_arguments(n_cells, typed: Sequence[tuple[str, Any, type]]) -> None:
    """Raise `ValueError` unless `n_cells` is an even integer >= 4 and each `(name, value, cls)`
    of `typed` holds an instance of `cls` (the solvers' argument structure, before any value)."""
    if (
        not isinstance(n_cells, int | np.integer)
        or isinstance(n_cells, bool)
        or n_cells < 4
        or n_cells % 2
    ):
        raise ValueError(f"n_cells must be an even integer >= 4; got {n_cells!r}.")
    for name, value, cls in typed:
        if not isinstance(value, cls):
            raise ValueError(f"{name} must be a {cls.__name__}; got {value!r}.")


def check_specs(specs: Sequence[Spec]) -> Any:
    """Check a solver's scalar inputs: raise for concrete ones, a mask for traced ones.

    Concrete inputs (an eager call) raise `ValueError` naming the input and what it takes when
    they are `None`, not real (strings, complex, objects), not finite (NaN, inf) or out of
    range, checking every entry of an array (a batch of solves; the Newton controls must be
    scalars); nothing is compiled (NumPy only). Traced inputs (under `jit`, `vmap`, `grad`)
    cannot raise: the returned boolean
    (`True` when every input is concrete) is `False` where one is non-finite or out of range,
    and the solvers then report `RESULTS.nonfinite` with NaN profiles (never a plausible
    number, never `successful`).
    """
    ok = True
    for spec in specs:
        x = spec.value() if callable(spec.value) else spec.value
        # values known now (an eager grad's tracers too) are checked in NumPy, and raise
        now = [value_now(v) for v in (x, spec.lo, spec.hi)]
        if all(v is not UNKNOWN for v in now):
            x, spec = now[0], spec._replace(lo=now[1], hi=now[2])
            what = _describe(spec)
            if x is None:
                raise ValueError(f"{spec.name} must be {what}; got {x!r}.")
            _check_real(spec.name, x)
            a = np.asarray(x)
            if a.ndim and spec.scalar:
                raise ValueError(f"{spec.name} must be a scalar; got an array of shape {a.shape}.")
            # an array is a batch of solves (jaxbc._src.solvers.batch): every entry checked
            finite = np.isfinite(a)
            if not np.all(finite):
                raise ValueError(f"{spec.name} must be {what}; got {a[~finite].flat[0].item()!r}.")
            lo, hi = float(np.asarray(spec.lo)), float(np.asarray(spec.hi))
            # as check_range, in NumPy: it would end with a JAX conversion, compiled once
            below = a <= lo if spec.lo_open else a < lo
            above = a >= hi if spec.hi_open else a > hi
            out = np.broadcast_to(below | above, a.shape)
            if np.any(out):
                # a solver's inputs are finite (refused above): an unbounded end is open
                where = _range(lo, hi, spec.lo_open, spec.hi_open or hi == np.inf)
                hint = f" {spec.hint}" if spec.hint else ""
                got = a[out].flat[0].item() if a.ndim else a.item()
                raise ValueError(f"{spec.name} must lie in {where}; got {got!r}.{hint}")
            continue
        if x is None:
            raise ValueError(f"{spec.name} must be a real number; got {x!r}.")
        x = jnp.asarray(x)
        if not jnp.issubdtype(x.dtype, jnp.floating) and not jnp.issubdtype(x.dtype, jnp.integer):
            raise ValueError(f"{spec.name} must be real; got an array of dtype {x.dtype}.")
        below = x <= spec.lo if spec.lo_open else x < spec.lo
        above = x >= spec.hi if spec.hi_open else x > spec.hi
        ok = ok & jnp.all(jnp.isfinite(x) & ~below & ~above)
    return ok


def material_specs(material: Material) -> list[Spec]:
    """The :class:`Spec` of a :class:`~jaxbc._src.solvers.closures.Material`'s fields."""
    return [
        Spec("e", material.e, 0.0, 1.0, lo_open=True),
        Spec("d_p", material.d_p, 0.0, lo_open=True),
        Spec("rho_p", material.rho_p, 0.0, lo_open=True),
        Spec("alpha_max", material.alpha_max, 0.0, 1.0, lo_open=True, hi_open=True),
        Spec("lun_alpha", material.lun_alpha, 0.0),
    ]


def control_specs(tol, max_iter) -> list[Spec]:
    """The Newton controls: `tol > 0` and an integer `max_iter >= 1` (both may be traced)."""
    if is_concrete(max_iter) and not isinstance(max_iter, bool) and max_iter is not None:
        if np.asarray(max_iter).dtype.kind not in "iu":
            raise ValueError(f"max_iter must be an integer >= 1; got {max_iter!r}.")
    return [Spec("tol", tol, 0.0, lo_open=True, scalar=True),
            Spec("max_iter", max_iter, 1.0, scalar=True)]  # fmt: skip


def checked_pair(np_op, jnp_op, a, b):
    """`op(a, b)` for a check: `np_op` in NumPy when both values are known now
    (concrete, or an eager `grad`'s tracers: no JAX operation, nothing compiled), else
    `jnp_op` in JAX; the result carries no derivative."""
    a_now, b_now = value_now(a), value_now(b)
    if a_now is not UNKNOWN and b_now is not UNKNOWN:
        with np.errstate(over="ignore", divide="ignore", invalid="ignore"):  # inf: refused
            return np_op(np.asarray(a_now), np.asarray(b_now))
    return jnp_op(jnp.asarray(a), jnp.asarray(b))


def ratio(a, b):
    """`a / b` for a check (:func:`checked_pair`)."""
    return checked_pair(np.divide, jnp.divide, a, b)


def wall_specs(name: str, wall: Wall) -> list[Spec]:
    """The :class:`Spec` of a wall's `mu`, `e_w`, `phi` (the `k` range: :func:`check_wall`)."""
    specs = [Spec(f"{name}.e_w", wall.e_w, 0.0, 1.0)]
    if wall.phi is not None:
        return specs + [Spec(f"{name}.phi", wall.phi, 0.0, 1.0)]
    return [Spec(f"{name}.mu", wall.mu, 0.0)] + specs


def check_wall(name: str, wall: Wall) -> Any:
    """Check a wall's inputs (:func:`check_specs`) and, concrete, its `k` range.

    `k = 3.5 mu (1 + e_w)` is checked against the wall's method (`Fit` to 10, ...); under
    `jit` such a wall gives NaN wall terms (and a failed solve), never a finite stress.
    Returns the mask of :func:`check_specs`.
    """
    ok = check_specs(wall_specs(name, wall))
    mu, e_w = value_now(wall.mu), value_now(wall.e_w)
    if wall.phi is not None or mu is UNKNOWN or e_w is UNKNOWN:
        return ok
    # k (Eq. 15) in NumPy: no JAX operation (and no compilation) before the solve
    k = k_parameter(np.asarray(mu, float), np.asarray(e_w, float))
    k = float(k) if np.ndim(k) == 0 else k  # a Python float: check_k converts without compiling
    wall.method.check_k(k, resolve_law(wall.law), name=f"{name}: k = 3.5 mu (1 + e_w)")
    return ok


def stack_walls(walls: Sequence[Wall]) -> Wall | None:
    """One :class:`Wall` with `mu`, `e_w`, `phi` stacked along a first axis, or `None`.

    Possible when the walls share their static fields and their method (the same object, or
    one without array parameters): then one evaluation serves them all. (:func:`wall_terms`
    also batches walls whose methods differ only in their array parameters, under `vmap`.)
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


def _stack(walls: Sequence[Wall]) -> tuple[Wall | None, bool]:
    """`(stacked wall, whether its method's leaves are stacked too)`, or `(None, False)`.

    As :func:`stack_walls`, and also for walls whose methods share their structure but not
    their array parameters (one wall model on both walls, cast separately by the solver; two
    `Fit(phi0=...)`): then the method's leaves are stacked along the same first axis and its
    `phi'` is evaluated under `vmap` over the walls (one traced copy, not one per wall)."""
    first = walls[0]
    if len(walls) == 1:
        return first, False
    plain = stack_walls(walls)
    if plain is not None:
        return plain, False
    tree = jax.tree_util.tree_structure(first)
    if any(jax.tree_util.tree_structure(w) != tree for w in walls[1:]):
        return None, False
    # every leaf stacked; JAX rebuilds the Wall (and its method) without validating again
    return jax.tree_util.tree_map(lambda *a: jnp.stack([jnp.asarray(x) for x in a]), *walls), True


def _phi(wall: Wall, u_slip, theta, dudn, mat: Material, batched: bool = False):
    """`(phi, u)` on the wall's faces: the specularity (Eq. 41, 43-44) and the slip it
    multiplies in Eq. 30 (spin-corrected, Eq. 45-46). The wall's leaves broadcast against
    the faces (stacked walls: a leading wall axis, as `u_slip`'s)."""
    if wall.phi is not None:
        return jnp.broadcast_to(wall.phi, jnp.shape(u_slip)).astype(u_slip.dtype), u_slip
    u = u_slip - 0.25 * mat.d_p * dudn if wall.spin else u_slip  # Eq. 45-46
    r = slip_over_root(u, theta)
    k = k_parameter(wall.mu, wall.e_w)
    law = resolve_law(wall.law)

    def phi(method, r, k):
        return phi_prime_in_range(method, r, k, law, wall.kinematics)

    if batched:  # the method's leaves have a leading wall axis, as r and k
        return jax.vmap(phi)(wall.method, r, k), u
    return phi(wall.method, r, k), u


def _dissipation(wall: Wall, theta, alpha, mat: Material):
    return dissipation_kernel(theta, contact_factor(alpha, mat), mat.rho_p, wall.e_w)


def _gathered(wall: Wall, faces: np.ndarray, batched: bool) -> Wall:
    """A stacked wall's leaves taken per face (`faces[i]`: the wall of face `i`): `mu`,
    `e_w`, `phi`, and the method's leaves too when they are stacked (`batched`)."""
    take = lambda a: None if a is None else jnp.asarray(a)[faces]  # noqa: E731
    if batched:
        return jax.tree_util.tree_map(take, wall)
    return dataclasses.replace(wall, mu=take(wall.mu), e_w=take(wall.e_w), phi=take(wall.phi))


def wall_specularities(walls: Sequence[Wall], u_slip, theta, dudn, mat: Material,
                       faces: np.ndarray | None = None) -> tuple[jax.Array, jax.Array]:  # fmt: skip
    """`(phi, u)` on every wall face: the specularity and the (spin-corrected) slip.

    One entry per face: `faces` (static, integers) names the wall of each entry of
    `u_slip`, `theta`, `dudn` (default: one face per wall, `arange(len(walls))`). Walls
    that share their method are evaluated in one vectorised call over all their faces
    (:func:`wall_terms`).
    """
    if faces is None:
        faces = np.arange(len(walls))
    faces = np.asarray(faces)
    stacked, batched = _stack(walls)
    if stacked is not None:
        if len(walls) > 1 and not np.array_equal(faces, np.arange(len(walls))):
            stacked = _gathered(stacked, faces, batched)  # one wall per face
        return _phi(stacked, u_slip, theta, dudn, mat, batched)
    phi, u = jnp.zeros_like(u_slip), jnp.zeros_like(u_slip)
    for i, w in enumerate(walls):
        on = np.flatnonzero(faces == i)
        p, v = _phi(w, u_slip[on], theta[on], dudn[on], mat)
        phi, u = phi.at[on].set(p), u.at[on].set(v)
    return phi, u


def wall_terms(walls: Sequence[Wall], u_slip, theta, alpha, dudn, mat: Material, contact=None,
               faces: np.ndarray | None = None):  # fmt: skip
    """`(S, D)` on each wall face (Eq. 30, 29): arrays shaped like `u_slip`.

    `u_slip`, `theta`, `alpha` are the wall-face values and `dudn` the slip gradient
    into the flow (used only by the spin correction), one entry per face; `faces` (static)
    names each face's wall (default: one face per wall, shape `(len(walls),)`). The
    contact factor `alpha g0 / alpha_max` is computed once for all faces and both terms,
    or given (`contact`: a solver's :func:`~jaxbc._src.solvers.closures.lun_closures` at
    the walls).
    """
    contact = contact_factor(alpha, mat) if contact is None else contact
    phi, u = wall_specularities(walls, u_slip, theta, dudn, mat, faces)
    e_w = jnp.stack([jnp.asarray(w.e_w, phi.dtype) for w in walls])
    if faces is not None:
        e_w = e_w[np.asarray(faces)]
    return (
        stress_kernel(phi * u, theta, contact, mat.rho_p),
        dissipation_kernel(theta, contact, mat.rho_p, e_w),
    )


def wall_dissipations(walls: Sequence[Wall], theta, alpha, mat: Material):
    """`D` (Eq. 29) on each wall, along the last axis of `theta` and `alpha`."""
    return jnp.stack(
        [_dissipation(w, theta[..., i], alpha[..., i], mat) for i, w in enumerate(walls)],
        axis=-1,
    )
