r"""Wall models: ``phi'(r)`` of one wall as a short piecewise Chebyshev series.

A wall has fixed friction and restitution, so its effective specularity coefficient is a
function of the normalised slip ``r`` alone. :func:`wall_model` builds it once from the
accurate method (the exact closed form for the rigid body with the planar step, quadrature
otherwise) and :class:`WallModel` evaluates it at the cost of a short polynomial.

**Representation.** ``phi'`` is even, known at ``r = 0``, smooth, and decays like ``c_1 / r``
(``c_1 = 2k/(7 sqrt(6 pi))`` for every law with ``g -> 1``; the full kinematics multiplies it by
``E[w_1/|w|] = 1 - 1/(2v^2) - ...``). With a scale ``a = alpha sqrt(1 + k_s^2)`` (``k_s`` is ``k``
stretched by ``psi_sat/7`` for laws that saturate late) and

.. math::

    \rho = |r|/a, \qquad q = 1/(1 + \rho), \qquad u = 1 - q = \rho/(1+\rho) \in [0, 1],

the function ``G(u) = phi'(r)/q`` is smooth on the closed interval ``[0, 1]`` and finite at
``u = 1`` (``r = inf``), where ``G(1) = c_1 / a``. ``[0, u_T]`` is cut into ``P`` equal pieces
and ``[u_T, 1]`` is one more (the tail). ``u_T`` corresponds to ``|r| = 5.5 sqrt(1 + k_s^2)``,
beyond which the exponentially small terms of ``phi'`` (``exp(-3 r^2 / (2(1 + k_s^2)))``) are
below rounding, so the tail is ``c_1 / r`` times a function of ``1/r^2`` only, which a short
series in ``u`` represents exactly to rounding all the way to ``r = inf`` (``u = 1``).
Each piece holds ``N`` Chebyshev coefficients of ``G``, interpolated at the ``N`` Chebyshev
points of the first kind (a DCT: the build is a matrix product, differentiable in the law).

**Evaluation** is one fused elementwise loop without a gather: the piece index is
``floor(u P / u_T)``; Clenshaw's recurrence runs over the ``N`` terms and picks each
coefficient from the ``P + 1`` pieces with a ``jnp.where`` chain on precomputed masks. The
derivative (a ``custom_jvp``) is a series of its own: ``d phi'/d rho = q^2 H(u)`` with
``H = (1 - u) G' - G``, whose ``N`` coefficients per piece are a fixed linear map of ``G``'s
(differentiated Chebyshev coefficients), evaluated by the same loop. (One loop with two outputs
sharing the recurrence would be cheaper, but XLA splits a two-output elementwise loop into two
that each recompute it.)

**Certification.** When the law's parameters are concrete, the model is compared with the
accurate method on a grid 10 times denser than the nodes in every piece, plus points
``q = (1 - u_T) 10^-j`` (``|r|`` up to ``~4e12 a``; ``4e4 a`` for user laws) in the far tail,
and ``max_rel_error`` records the largest relative deviation. If it exceeds ``rtol`` the build
is repeated with more terms (up to :data:`MAX_TERMS`); sizes for a traced build come from
:data:`SIZES` alone.
"""

from __future__ import annotations

import dataclasses
import functools
import math
from typing import ClassVar

import jax
import jax.numpy as jnp
import numpy as np

from jaxbc._src.collision import k_parameter, law_kind
from jaxbc._src.domain import check_choice, is_concrete
from jaxbc._src.methods.base import Method
from jaxbc._src.methods.exact import phi_prime_exact
from jaxbc._src.methods.quadrature import quadrature_phi_prime

__all__ = ["FLOORS", "MAX_TERMS", "SIZES", "WallModel", "wall_model"]

#: Map scale ``alpha`` (``a = alpha sqrt(1 + k_s^2)``) and tail start ``|r| / sqrt(1 + k_s^2)``.
ALPHA = 1.5
R_TAIL = 5.5
_RHO_T = R_TAIL / ALPHA
U_TAIL = _RHO_T / (1.0 + _RHO_T)

#: ``(rtol at least, pieces, terms)``: the smallest sizes meeting ``rtol`` for ``k`` in
#: ``[0, 10]`` (``benchmarks/bench_wall_model.py --calibrate``, rigid body, planar: k <= 4 needs
#: 6/8/10/12/14 terms for 1e-6/-8/-10/-12/-13, k = 7-10 two more; Wu and the full kinematics
#: need no more at 1e-10).
SIZES: tuple[tuple[float, int, int], ...] = (
    (1e-6, 8, 8),
    (1e-8, 8, 10),
    (1e-10, 8, 12),
    (1e-12, 8, 16),
    (0.0, 8, 16),
)
#: Largest number of terms tried when a concrete build misses ``rtol`` with the table's size.
MAX_TERMS = 32
_CHECK_DENSITY = 10  # check points per node, in every piece
#: Extra check points ``q = (1 - u_T) 10^-j``, ``j = 1..J``, in the far tail (``|r|`` up to
#: ``~4 a 10^J``). The quadrature for a user law without ``psi_sat`` loses accuracy at large
#: ``r`` (7e-11 at ``r = 1.6e6``, 2e-2 at ``1.6e15`` for ``g = tanh(psi/7)``), so user laws are
#: checked to ``|r| ~ 4e4 a`` only; beyond, ``r phi'`` is constant to ``O(1/r^2)`` and the
#: smooth tail series cannot depart from its checked values near ``u = 1``.
_TAIL_DECADES = {"exact": 12, "known": 12, "user": 4}

#: Quadrature nodes of the accurate method, per kinematics (32 reach ~1e-13 with the full
#: kinematics, against jaxbc/data/law_reference.json; 24 are 2.5e-10 off there).
METHOD_NODES = {"planar": 24, "full": 32}

#: Smallest ``rtol`` the accurate method can certify (its own error, with a margin), float64.
FLOORS = {"exact": 1e-13, "known": 1e-11, "user": 1e-10}
_FLOOR_FLOAT32 = 2e-6


def _kind(law, kinematics):
    """``"exact"``, ``"known"`` (rigid/Wu by quadrature) or ``"user"``."""
    kind = law_kind(law)
    if kind == "rigid" and kinematics == "planar":
        return "exact"
    return "user" if kind == "user" else "known"


def _law_name(law):
    kind = law_kind(law)
    return type(law).__name__ if kind == "user" else kind


def _k(law):
    return k_parameter(law.mu, law.e_w)


def _psi_ref(law):
    """``psi`` beyond which ``g = 1`` (as the quadrature uses it): the law's ``psi_sat``, else
    its last kink (7 for the rigid body, ``psi_crit < 7`` for Wu et al.)."""
    ps = getattr(law, "psi_sat", None)
    if ps is None:
        br = getattr(law, "psi_breaks", None)
        br = () if br is None else tuple(br)
        ps = br[-1] if len(br) else None
    return ps


def _accurate(law, kinematics, r):
    """The accurate method for this law: exact (rigid, planar) or quadrature."""
    k = _k(law)
    if _kind(law, kinematics) == "exact":
        return phi_prime_exact(r, jnp.asarray(k, r.dtype))
    return quadrature_phi_prime(
        r, jnp.asarray(k, r.dtype), law, kinematics, METHOD_NODES[kinematics]
    )


def _scale(law, dtype):
    k = jnp.asarray(_k(law), dtype)
    ps = _psi_ref(law)
    if ps is not None:
        k = k * jnp.maximum(jnp.asarray(ps, dtype) / 7.0, 1.0)
    return ALPHA * jnp.sqrt(1.0 + k * k)


# --------------------------------------------------------------------------------------------
# Evaluation


def _series(coef, rho, pieces, power=1):
    """``S(x(u)) q^power`` at ``rho = |r|/a``, ``S`` the piecewise series ``coef``.

    ``coef`` is ``(pieces + 1, N)`` in the dtype of ``rho``. One elementwise loop: the
    coefficients of each term are selected among the pieces by a ``where`` chain on
    precomputed masks (no gather), then Clenshaw's recurrence.
    """
    P = pieces
    n = coef.shape[-1]
    q = 1.0 / (1.0 + rho)
    u = 1.0 - q  # exactly 1 at rho = inf
    t = u * (P / U_TAIL)
    tail = t >= P
    ip = jnp.clip(jnp.floor(t), 0.0, P - 1)
    x = jnp.where(tail, 1.0 - q * (2.0 / (1.0 - U_TAIL)), 2.0 * (t - ip) - 1.0)
    masks = [t >= p for p in range(1, P)] + [tail]

    def pick(j):
        c = coef[0, j]
        for p, m in enumerate(masks, start=1):
            c = jnp.where(m, coef[p, j], c)
        return c

    x2 = x + x
    b1 = b2 = jnp.zeros_like(x)
    for j in range(n - 1, 0, -1):
        b1, b2 = pick(j) + x2 * b1 - b2, b1
    s = pick(0) + x * b1 - b2
    return s * q if power == 1 else s * (q * q)


@functools.cache
def _derivative_map(pieces, n):
    """``M`` with ``H_p = G_p @ M[p]``: ``H = (1 - u) dG/du - G``, so ``d phi'/d rho = q^2 H``.

    (``phi' = G(u) q`` with ``du/d rho = q^2``, ``dq/d rho = -q^2``.) ``H`` is a polynomial of
    the same degree as ``G`` on each piece, so the derivative is a series of ``N`` terms too.
    """
    from numpy.polynomial import chebyshev as C

    lo = [U_TAIL * p / pieces for p in range(pieces)] + [U_TAIL]
    hi = [U_TAIL * (p + 1) / pieces for p in range(pieces)] + [1.0]
    M = np.zeros((pieces + 1, n, n))
    for p in range(pieces + 1):
        h = hi[p] - lo[p]
        one_minus_u = np.array([1.0 - lo[p] - h / 2.0, -h / 2.0])  # 1 - u in T_0, T_1 of x
        for m in range(n):
            g = np.zeros(n)
            g[m] = 1.0
            dg = C.chebder(g) * (2.0 / h) if m > 0 else np.zeros(1)
            out = C.chebsub(C.chebmul(one_minus_u, dg), g)
            M[p, m, : min(n, out.size)] = out[:n]
    return M


def _derivative_coef(coef, pieces):
    M = jnp.asarray(_derivative_map(pieces, coef.shape[-1]), coef.dtype)
    return jnp.einsum("pm,pmn->pn", coef, M)


def _is_zero(t):
    return type(t) is jax.custom_derivatives.SymbolicZero


def _apply_value(coef, scale, r, pieces):
    return _series(coef, jnp.abs(r) / scale, pieces)


_apply = jax.custom_jvp(_apply_value, nondiff_argnums=(3,))


def _apply_jvp(pieces, primals, tangents):
    # The value and the derivative are two series of their own (XLA splits a two-output
    # elementwise loop into two loops that would each recompute a shared recurrence).
    coef, scale, r = primals
    dcoef, dscale, dr = tangents
    rho = jnp.abs(r) / scale
    phi = _series(coef, rho, pieces)
    out = jnp.zeros_like(phi)
    if not (_is_zero(dscale) and _is_zero(dr)):
        dphi = _series(_derivative_coef(coef, pieces), rho, pieces, power=2)  # d phi'/d rho
        if not _is_zero(dr):
            out = out + dphi * (jnp.sign(r) / scale) * dr
        if not _is_zero(dscale):  # d rho/d scale = -rho/scale
            fin = jnp.isfinite(rho)
            out = out - jnp.where(fin, dphi * jnp.where(fin, rho, 0.0), 0.0) / scale * dscale
    if not _is_zero(dcoef):
        out = out + _series(dcoef, rho, pieces)  # linear in the coefficients
    return phi, out


_apply.defjvp(_apply_jvp, symbolic_zeros=True)
# One compiled program per shape and dtype (eagerly, the ~200 operations would be dispatched one
# by one); inside a user's jit it is inlined.
_apply_jit = jax.jit(_apply, static_argnums=(3,))


@functools.partial(jax.jit, static_argnums=(3,))
def _value_and_derivative(coef, scale, r, pieces):
    rho = jnp.abs(r) / scale
    phi = _series(coef, rho, pieces)
    dphi = _series(_derivative_coef(coef, pieces), rho, pieces, power=2)
    return phi, dphi * (jnp.sign(r) / scale)


# --------------------------------------------------------------------------------------------
# The model


def _pytree(cls, data, meta):
    cls = dataclasses.dataclass(frozen=True, eq=False)(cls)  # hashable by identity (jax.jit)
    jax.tree_util.register_dataclass(cls, data_fields=data, meta_fields=meta)
    return cls


class WallModel(Method):
    """``phi'(r)`` of one wall (fixed law and kinematics), a piecewise Chebyshev series.

    Build with :func:`wall_model`. Calling ``model(r)`` evaluates ``phi'`` elementwise
    (broadcasting, even in ``r``, ``r = +-inf`` gives 0, NaN propagates) in the floating dtype of
    ``r``; it is jit-able, vmap-able and differentiable (in ``r`` by a ``custom_jvp`` that
    differentiates the series in the same pass, and in the coefficients, hence in the law's
    parameters through the build).

    A wall model is also a method (:class:`jaxbc.methods.Method`) for its own wall:
    ``effective_specularity(r, law=model.law, method=model)``, ``specularity(u, theta,
    law=model.law, method=model)`` and ``couette.Wall(mu, e_w, law=..., method=model)`` use it;
    a different law, ``k`` or kinematics raises ``ValueError`` (NaN under ``jit`` for a
    different ``k``).

    Parameters
    ----------
    coef : jax.Array
        ``(pieces + 1, terms)`` Chebyshev coefficients of ``G(u) = phi'/q`` (last row: the tail).
    scale : jax.Array
        ``a``: ``rho = |r| / a``.
    max_rel_error : jax.Array
        Largest relative deviation from the accurate method found when built, over a check grid
        10 times denser than the nodes and the far tail (NaN when built under a transformation,
        where it cannot be certified).
    law : pytree
        The collision law the model was built for (its leaves are leaves of the model).
    pieces, terms : int
        Static sizes.
    kinematics : str
        ``"planar"`` or ``"full"``.
    rtol : float
        The tolerance asked for.
    method : str
        The accurate method it was built from (``"exact"`` or ``"quadrature(nodes=n)"``).

    Raises
    ------
    ValueError
        Used as a method for another wall (law kind, parameters or kinematics).
    """

    name: ClassVar[str] = "wall_model"
    laws: ClassVar[tuple[str, ...]] = ("rigid", "wu", "user")
    instead: ClassVar[str] = "a wall model built for this wall"

    coef: jax.Array
    scale: jax.Array
    max_rel_error: jax.Array
    law: object
    pieces: int
    terms: int
    kinematics: str
    rtol: float
    method: str

    def __call__(self, r):
        r = jnp.asarray(r)
        if not jnp.issubdtype(r.dtype, jnp.floating):
            r = r.astype(jnp.result_type(float))
        dtype = r.dtype
        return _apply_jit(self.coef.astype(dtype), self.scale.astype(dtype), r, self.pieces)

    def supports(self, law_kind_: str, kinematics: str) -> bool:
        """Only its own law kind and kinematics."""
        return law_kind_ == law_kind(self.law) and kinematics == self.kinematics

    def own_kinematics(self) -> str:
        """The kinematics the model was built with."""
        return self.kinematics

    def check_wall(self, law, k, by_name: bool) -> None:
        """Raise ``ValueError`` if a concrete ``law`` (or ``k``) is not the wall's own.

        A law given by name carries only its shape (``nu``): then ``k`` is compared.
        """
        if type(law) is not type(self.law):
            raise ValueError(
                f"this wall model was built for {self.law!r}; it cannot evaluate {law!r}."
            )
        if by_name:
            law = dataclasses.replace(law, mu=self.law.mu, e_w=self.law.e_w)
            if is_concrete(k) and not np.all(np.asarray(k) == np.asarray(_k(self.law))):
                raise ValueError(
                    f"k conflicts with this wall model, built for k = {float(_k(self.law)):.6g} "
                    f"({self.law!r}); build one for that wall with jaxbc.wall_model(...)."
                )
        mine = jax.tree_util.tree_leaves(self.law)
        theirs = jax.tree_util.tree_leaves(law)
        pairs = list(zip(mine, theirs, strict=True))
        if all(is_concrete(a) and is_concrete(b) for a, b in pairs) and not all(
            np.array_equal(np.asarray(a), np.asarray(b)) for a, b in pairs
        ):
            raise ValueError(
                f"this wall model was built for {self.law!r}, not {law!r}: build one for that "
                "wall with jaxbc.wall_model(law, kinematics=...)."
            )

    def evaluate(self, r, k, law, kinematics):
        """``self(r)``; NaN where ``k`` is not this wall's (a traced law cannot be compared)."""
        k_self = jnp.asarray(_k(self.law), r.dtype)
        return jnp.where(k == k_self, self(r), jnp.nan)

    def value_and_derivative(self, r):
        """``(phi', d phi'/dr)`` in one pass."""
        r = jnp.asarray(r)
        if not jnp.issubdtype(r.dtype, jnp.floating):
            r = r.astype(jnp.result_type(float))
        dtype = r.dtype
        return _value_and_derivative(
            self.coef.astype(dtype), self.scale.astype(dtype), r, self.pieces
        )


WallModel = _pytree(
    WallModel,
    data=["coef", "scale", "max_rel_error", "law"],
    meta=["pieces", "terms", "kinematics", "rtol", "method"],
)


def _cheb_nodes(n):
    return np.cos(np.pi * (np.arange(n) + 0.5) / n)  # x_j, descending


def _dct_matrix(n):
    """``c = T g``: Chebyshev coefficients from values at the first-kind points."""
    j = np.arange(n) + 0.5
    m = np.arange(n)[:, None]
    T = (2.0 / n) * np.cos(np.pi * m * j[None, :] / n)
    T[0] *= 0.5
    return T


def _node_points(pieces, n, dtype):
    """``(u, q)`` at the nodes, ``(pieces + 1, n)``, q computed without cancellation."""
    x = _cheb_nodes(n)
    lo = U_TAIL * np.arange(pieces) / pieces
    hi = U_TAIL * np.arange(1, pieces + 1) / pieces
    u = lo[:, None] + (hi - lo)[:, None] * (x + 1.0) / 2.0
    q = 1.0 - u
    qt = (1.0 - U_TAIL) * (1.0 - x) / 2.0
    u = np.vstack([u, 1.0 - qt])
    q = np.vstack([q, qt])
    return u, q


def _check_points(pieces, n, decades):
    """``(u, q)`` of the check grid: ``10 n`` points per piece plus the far tail."""
    m = _CHECK_DENSITY * n
    x = np.linspace(-1.0, 1.0, m)
    lo = U_TAIL * np.arange(pieces) / pieces
    hi = U_TAIL * np.arange(1, pieces + 1) / pieces
    u = (lo[:, None] + (hi - lo)[:, None] * (x + 1.0) / 2.0).ravel()
    q = 1.0 - u
    qt = (1.0 - U_TAIL) * (1.0 - x[:-1]) / 2.0  # the tail piece, without u = 1 (r = inf)
    far = (1.0 - U_TAIL) * 10.0 ** -np.arange(1.0, decades + 1)
    qt = np.concatenate([qt, far])
    return np.concatenate([u, 1.0 - qt]), np.concatenate([q, qt])


def _build_impl(law, kinematics, pieces, n, certify):
    dtype = jnp.result_type(*jax.tree_util.tree_leaves(law), float)
    a = _scale(law, dtype)
    u, q = _node_points(pieces, n, dtype)
    r_nodes = a * jnp.asarray(u / q, dtype)
    if certify:
        uc, qc = _check_points(pieces, n, _TAIL_DECADES[_kind(law, kinematics)])
        r_check = a * jnp.asarray(uc / qc, dtype)
        r_all = jnp.concatenate([r_nodes.ravel(), r_check])
    else:
        r_all = r_nodes.ravel()
    vals = _accurate(law, kinematics, r_all)
    g = vals[: r_nodes.size].reshape(r_nodes.shape) / jnp.asarray(q, dtype)
    coef = g @ jnp.asarray(_dct_matrix(n).T, dtype)
    if certify:
        ref = vals[r_nodes.size :]
        got = _series(coef, r_check / a, pieces)
        tiny = jnp.finfo(dtype).tiny
        err = jnp.max(jnp.abs(got - ref) / jnp.maximum(jnp.abs(ref), tiny))
        err = jnp.where(jnp.all(jnp.isfinite(ref)), err, jnp.nan)
    else:
        err = jnp.asarray(jnp.nan, dtype)
    return coef, a, err


_build = jax.jit(_build_impl, static_argnums=(1, 2, 3, 4))


def _floor(law, kinematics, dtype):
    if jnp.finfo(dtype).bits < 64:
        return _FLOOR_FLOAT32
    return FLOORS[_kind(law, kinematics)]


def _sizes(rtol):
    for lim, p, n in SIZES:
        if rtol >= lim:
            return p, n
    return SIZES[-1][1:]  # pragma: no cover - the last entry has lim 0


def wall_model(law, *, kinematics="planar", rtol=1e-10, certify=None) -> WallModel:
    """Build the wall model ``phi'(r)`` of one wall: ``law`` and ``kinematics`` fixed.

    Parameters
    ----------
    law : collision law pytree
        :class:`~jaxbc.RigidBody`, :class:`~jaxbc.WuEtAl` or a user law (a pytree with ``mu``,
        ``e_w`` and ``g(psi)``; ``psi_breaks`` and ``psi_sat`` are used if present).
        Its parameters may be traced: the build is a JAX computation, differentiable in them.
    kinematics : {"planar", "full"}
        As for :func:`~jaxbc.effective_specularity`.
    rtol : float
        Relative tolerance (static). Sizes come from :data:`SIZES`; a concrete build that misses
        ``rtol`` on its check grid is repeated with more terms (up to :data:`MAX_TERMS`).
    certify : bool, optional
        Compare with the accurate method on the check grid (``max_rel_error``). Default: when
        the law's parameters are concrete. Under a transformation the check costs ten times
        the build and cannot act on its result; ``max_rel_error`` is then NaN.

    Returns
    -------
    WallModel

    Raises
    ------
    ValueError
        For ``rtol <= 0`` or not a number, an unknown ``kinematics``, ``rtol`` below what the
        accurate method can certify (the message states that floor), or a concrete build that
        cannot reach ``rtol``.
    """
    check_choice("kinematics", kinematics, ("planar", "full"))
    if isinstance(rtol, bool) or not isinstance(rtol, (int, float, np.floating, np.integer)):
        raise ValueError(f"rtol must be a positive number (static); got {rtol!r}.")
    rtol = float(rtol)
    if not rtol > 0.0:
        raise ValueError(f"rtol must be > 0; got {rtol!r}.")
    leaves = jax.tree_util.tree_leaves(law)
    if not callable(getattr(law, "g", None)) or getattr(law, "mu", None) is None:
        raise ValueError(f"law {law!r} is not a collision law (needs mu, e_w and g(psi)).")
    dtype = jnp.result_type(*leaves, float)
    floor = _floor(law, kinematics, dtype)
    kind = _kind(law, kinematics)
    method = "exact" if kind == "exact" else f"quadrature(nodes={METHOD_NODES[kinematics]})"
    if rtol < floor:
        raise ValueError(
            f"rtol={rtol:g} is below the floor {floor:g} that the accurate method ({method}) "
            f"can certify for law {_law_name(law)!r} with {kinematics!r} kinematics."
        )
    concrete = all(is_concrete(x) for x in leaves)
    if certify is None:
        certify = concrete
    pieces, n = _sizes(rtol)
    while True:
        coef, a, err = _build(law, kinematics, pieces, n, bool(certify))
        if not (certify and concrete):
            break
        e = float(err)
        if e <= rtol:
            break
        if n >= MAX_TERMS or not math.isfinite(e):
            raise ValueError(
                f"the wall model for law {_law_name(law)!r} ({kinematics!r} kinematics) reaches "
                f"only {e:.3g} relative error with {pieces} pieces of {n} terms; rtol={rtol:g}."
            )
        n = min(n + 4, MAX_TERMS)
    return WallModel(
        coef=coef,
        scale=a,
        max_rel_error=err,
        law=law,
        pieces=pieces,
        terms=n,
        kinematics=kinematics,
        rtol=rtol,
        method=method,
    )
