"""Single particle–wall collision laws with in-plane spin (Eq. 1–26, 33–34).

Each law is a frozen dataclass registered as a JAX pytree, so its parameters can be
differentiated, vmapped and passed through `jit`. A law is characterised by its impulse ratio
`g(psi) = f/mu` as a function of the normalised contact-patch angle
`psi = 7 c~_t,i / (k c_n,i)` (docs/model.md); everything else (rebound velocities, `e_t`, the
tangential momentum given to the wall) follows from `g`. A user law is any pytree with the
attributes `mu`, `e_w` and a method `g(psi)`; subclassing :class:`CollisionLaw` gives it all
the derived quantities below.

Sign conventions: `c_n > 0` is the approach speed towards the wall, `c_t` the tangential
velocity of the centre, `omega` the in-plane spin, `R omega` positive when it reduces the
contact-point velocity `c~_t = c_t - R omega` (Eq. 7).
"""

from __future__ import annotations

from typing import ClassVar

import jax
import jax.numpy as jnp
import numpy as np
from jax.typing import ArrayLike

from jaxbc._src.domain import UNKNOWN, check_arrays, check_range, in_float32, nan_where, value_now
from jaxbc._src.pytree import pytree

__all__ = [
    "WU_NU_RANGE",
    "WU_POLYNOMIAL",
    "CollisionLaw",
    "RigidBody",
    "WuEtAl",
    "k_parameter",
    "resolve_law",
]


@in_float32
def k_parameter(mu: ArrayLike, e_w: ArrayLike) -> jax.Array:
    """`k = (7/2) mu (1 + e_w)` (Eq. 15), the no-sliding bound on `|c~_t| / c_n`.

    Parameters
    ----------
    mu : array_like
        Particle–wall friction coefficient (meaningful for `mu >= 0`; not checked here).
    e_w : array_like
        Normal particle–wall restitution coefficient (meaningful for `0 <= e_w <= 1`; not
        checked here). `mu` and `e_w` broadcast.

    Returns
    -------
    jax.Array
        `k`, the plain product `3.5 * mu * (1 + e_w)`: its type and dtype are those the
        arithmetic gives (a `jax.Array` for JAX input; a NumPy or Python scalar for NumPy or
        Python numbers).

    Raises
    ------
    ValueError
        For non-numeric, complex or `None` input, or shapes that do not broadcast (naming
        the parameter). Nothing else: there is no domain check, so negative `mu` or
        `e_w > 1` give a value; :class:`RigidBody` and :func:`jaxbc.specularity` check their
        `mu` and `e_w`. Python lists are taken as NumPy arrays.
    """
    check_arrays(mu=mu, e_w=e_w)
    mu, e_w = (np.asarray(x) if isinstance(x, (list, tuple)) else x for x in (mu, e_w))
    return 3.5 * mu * (1.0 + e_w)


#: `|psi|` standing for `psi = inf` (every collision slides); `1e15**2` stays finite in float32.
_PSI_INF = 1e15


class CollisionLaw:
    """Derived single-collision quantities shared by every law (Eq. 12–14, 20, 24–26, 33–34).

    What the methods for `phi'` need to know about a law is carried by the law:
    :attr:`kind` (`"rigid"`, `"wu"` or `"user"`: which methods support it),
    :attr:`psi_breaks` (ascending `psi` where `g` is not smooth), :attr:`psi_sat` (`g = 1`
    beyond it, or `None`), :attr:`polynomial` (`g` below `psi_sat` as a cubic, or `None`: the
    quadrature's closed-form kernels follow from it), :attr:`no_sliding_limit` (`g'(0)`, the
    value at `k = inf`) and :attr:`phi_prime_bound` (`sup g(psi)/psi`). A user law may
    override them; `psi_breaks` and `psi_sat` sharpen and speed up the quadrature.

    A subclass declares the fields `mu` and `e_w` (a frozen dataclass registered as a JAX
    pytree, as :class:`RigidBody` is) and implements `g(psi)`, the impulse ratio `f/mu`
    for `psi >= 0` (finite, `>= 0`; `g = 1` where the contact slides, Eq. 15, 22).

    Raises
    ------
    ValueError
        From `__post_init__` (run by a dataclass subclass's constructor, and only there: JAX
        rebuilds the pytree without it, see `jaxbc._src.pytree`): a concrete `mu < 0`, `e_w`
        outside `[0, 1]`, or a `mu` or `e_w` that is `None`, non-numeric or complex, naming
        the field. Traced out-of-range entries (under `jit`/`vmap`/`grad`) become NaN
        instead. The velocity methods raise `ValueError` for non-numeric, complex or `None`
        velocities and for shapes that do not broadcast, naming them.
    NotImplementedError
        From :meth:`g` (and so every derived quantity) if a subclass does not override it.
    """

    kind: ClassVar[str] = "user"
    mu: jax.Array
    e_w: jax.Array

    @property
    def psi_breaks(self) -> tuple:
        """`psi` where `g` is not smooth, ascending (none known for a user law)."""
        return ()

    @property
    def psi_sat(self):
        """`psi` beyond which every collision slides (`g = 1`); `None` if unknown."""
        return None

    @property
    def polynomial(self) -> tuple[float, float, float] | None:
        """`(c1, c2, c3)` with `g = c1 psi + c2 psi^2 + c3 psi^3` below :attr:`psi_sat`, or
        `None` (not a known polynomial: the quadrature then integrates `g` by nodes). The
        quadrature takes its closed-form kernels from it (linear: the clipped Gaussian mean;
        cubic: truncated Gaussian moments, docs/methods.md)."""
        return None

    @property
    def no_sliding_limit(self) -> float:
        """`phi'` as `k -> inf` at finite `r`: `g'(0)` (docs/model.md, (D)); NaN if not known."""
        poly = self.polynomial
        return float("nan") if poly is None else poly[0]

    @property
    def phi_prime_bound(self) -> float:
        """Upper bound of `phi'(r, k)` over all `r`, `k`: `sup_psi g(psi)/psi` (`inf` if not
        known; see :func:`jaxbc.methods.phi_prime_bound`)."""
        poly = self.polynomial
        if poly is None:
            return float("inf")
        c1, c2, c3 = poly
        # g/psi = c1 + c2 psi + c3 psi^2, a parabola: its vertex when it opens downwards
        return c1 - c2 * c2 / (4.0 * c3) if c3 < 0 and c2 > 0 else max(c1, 0.0)

    def __post_init__(self):
        # required: None is refused here; JAX's own rebuilding never calls the constructor
        object.__setattr__(self, "mu", check_range("mu", self.mu, 0.0, required=True))
        object.__setattr__(self, "e_w", check_range("e_w", self.e_w, 0.0, 1.0, required=True))

    @property
    def k(self):
        """`k = (7/2) mu (1 + e_w)`."""
        return k_parameter(self.mu, self.e_w)

    def _kinematics(self, c_n, c_t, spin_velocity):
        """Checked velocities of one collision (named errors, lists as arrays)."""
        check_arrays(c_n=c_n, c_t=c_t, spin_velocity=spin_velocity, mu=self.mu, e_w=self.e_w)
        return jnp.asarray(c_n), jnp.asarray(c_t), jnp.asarray(spin_velocity)

    def g(self, psi):  # pragma: no cover - overridden
        raise NotImplementedError

    @in_float32
    def psi(self, c_n, c_t, spin_velocity=0.0):
        """Normalised contact-patch angle `psi = 2 tan(theta_ci) / ((1+e_w) mu)` (Eq. 21)."""
        c_n, c_t, spin_velocity = self._kinematics(c_n, c_t, spin_velocity)
        return 7.0 * (c_t - spin_velocity) / (self.k * c_n)

    def _abs_psi(self, c_n, c_t, spin_velocity):
        """`(|psi|, k c_n, slip)`, with `|psi|` and its derivatives finite for finite input.

        `psi = 7 |c~_t| / (k c_n)` is formed from both terms scaled by their larger one, so
        that neither the ratio nor its derivative (`-7 |c~_t| / (k c_n)^2`) overflows when
        `k c_n` is tiny. Beyond `|psi| = 1e15` (`k c_n = 0` included: a frictionless wall,
        a grazing particle) every collision slides, and `|psi|` is taken as 1e15 there
        (double `where`: `g` is 1, its derivative 0), the limit `psi -> inf` of Eq. 15, 22.
        """
        c_n, c_t, spin_velocity = self._kinematics(c_n, c_t, spin_velocity)
        slip = c_t - spin_velocity
        q = self.k * c_n
        s7 = 7.0 * jnp.abs(slip)
        # the scale carries no derivative: psi = (s7/m)/(q/m) for any m > 0
        m = jax.lax.stop_gradient(jnp.maximum(s7, q))
        m = jnp.where(m > 0, m, jnp.ones_like(m))
        sn, qn = s7 / m, q / m  # in [0, 1], one of them 1
        big = _PSI_INF
        nan = jnp.isnan(sn) | jnp.isnan(qn)  # NaN stays NaN
        ok = ((qn > 0) & (sn <= big * qn)) | nan
        a = sn / jnp.where(ok, qn, jnp.ones_like(qn))
        return jnp.where(ok, a, jnp.full_like(a, big)), q, slip

    @in_float32
    def impulse_ratio(self, c_n, c_t, spin_velocity=0.0):
        """`f = |J_t|/|J_n| = mu g(|psi|)` (Eq. 14, 21); `mu g(inf)` where `k c_n = 0`."""
        return self.mu * self.g(self._abs_psi(c_n, c_t, spin_velocity)[0])

    @in_float32
    def tangential_impulse(self, c_n, c_t, spin_velocity=0.0):
        """Tangential momentum the particle gives the wall, per unit mass (Eq. 33–34).

        `M_t / m = (2k/7) c_n g(|psi|) sign(c~_t)`; for the rigid body this is
        `(2/7) c~_t` without sliding and `mu (1+e_w) c_n sign(c~_t)` with sliding. Finite,
        with finite derivatives, for `mu = 0`, `c_n = 0` and `c~_t = 0` (0 there; the
        derivative in `mu` at `mu = 0` is the sliding one, `(1+e_w) c_n g(inf) sign(c~_t)`).
        """
        a, q, slip = self._abs_psi(c_n, c_t, spin_velocity)
        return (2.0 / 7.0) * q * self.g(a) * jnp.sign(slip)

    @in_float32
    def rebound(self, c_n, c_t, spin_velocity=0.0):
        """Rebound `(c_n,r, c_t,r, R omega_r)` of one collision (Eq. 9–11, 16–19).

        `c_n,r = -e_w c_n` (away from the wall); tangential momentum and angular momentum
        change by the impulse `J_t = -m M_t`, with `I = (2/5) m R^2` (Eq. 11).
        """
        c_n, c_t, spin_velocity = self._kinematics(c_n, c_t, spin_velocity)
        jt = -self.tangential_impulse(c_n, c_t, spin_velocity)
        # Eq. 11 with I = 2mR^2/5: R d(omega) = -(5/2) J_t / m, so R omega_r = R omega_i - (5/2) J_t
        return -self.e_w * c_n, c_t + jt, spin_velocity - 2.5 * jt

    @in_float32
    def tangential_restitution(self, c_n, c_t, spin_velocity=0.0):
        """`e_t = c_t,r / c_t,i` (Eq. 13; Eq. 20 for the rigid body, Eq. 24 for Wu et al.).

        At `c_t = 0` without spin (`0/0`) the limit `c_t -> 0`: `M_t -> 2 g'(0) c_t` (`psi ->
        0`), so `e_t = 1 - 2 g'(0)` (5/7 for the rigid body, `1 - 2 c1 = 0.812` for Wu et al.),
        and 1 where `k c_n = 0` (no tangential impulse). With spin, `c_t = 0` gives `+-inf`
        (`c_t,r / 0`).
        """
        c_n, c_t, spin_velocity = self._kinematics(c_n, c_t, spin_velocity)
        m_t = self.tangential_impulse(c_n, c_t, spin_velocity)
        at_rest = (c_t == 0) & (spin_velocity == 0)
        e_t = 1.0 - m_t / jnp.where(at_rest, jnp.ones_like(c_t), c_t)
        # g'(0+) as g(p)/p at a tiny p: exact for a law linear near 0 (no cancellation)
        p = jnp.asarray(1e-20, e_t.dtype)
        q = self.k * c_n
        limit = jnp.where(q > 0, 1.0 - 2.0 * self.g(p) / p, jnp.where(jnp.isnan(q), q, 1.0))
        return jnp.where(at_rest, limit, e_t)

    @in_float32
    def rebound_patch_velocity(self, psi):
        """`Psi_cr = psi - 7 sign(psi) g(|psi|)` (Eq. 25–26)."""
        return psi - 7.0 * jnp.sign(psi) * self.g(jnp.abs(psi))

    @in_float32
    def slides(self, c_n, c_t, spin_velocity=0.0):
        """True where the contact slides throughout (`g = 1`; Eq. 15 / `psi >= psi_crit`)."""
        return self.g(self._abs_psi(c_n, c_t, spin_velocity)[0]) >= 1.0


@pytree
class RigidBody(CollisionLaw):
    """Rigid-body collision with Coulomb friction (Eq. 15–20).

    `g(psi) = min(psi/7, 1)`: no sliding for `psi <= 7` (Eq. 15), sliding beyond.

    Parameters
    ----------
    mu : array_like
        Particle–wall friction coefficient, `mu >= 0`; stored as a `jax.Array`.
    e_w : array_like
        Normal particle–wall restitution coefficient, `0 <= e_w <= 1`; stored as a
        `jax.Array`. `mu` and `e_w` broadcast in every derived quantity, e.g.
        :attr:`k` (Eq. 15).

    Raises
    ------
    ValueError
        For a concrete `mu < 0` or `e_w` outside `[0, 1]`, or non-numeric or complex `mu`
        or `e_w`, or `None` (naming the field). Traced out-of-range entries become NaN
        instead. Only the constructor checks: JAX rebuilds the pytree (`tree_map`, `vmap`,
        `jit`) without it.
    """

    kind: ClassVar[str] = "rigid"
    mu: jax.Array
    e_w: jax.Array

    @property
    def psi_breaks(self) -> tuple:
        """`(7,)`: the onset of sliding (Eq. 15)."""
        return (7.0,)

    @property
    def psi_sat(self):
        """7: every collision slides beyond (Eq. 15)."""
        return 7.0

    @property
    def polynomial(self):
        """`(1/7, 0, 0)`: `g = psi/7` below 7 (Eq. 15)."""
        return (1.0 / 7.0, 0.0, 0.0)

    @in_float32
    def g(self, psi):
        """Impulse ratio `f/mu = min(|psi|/7, 1)`."""
        return jnp.minimum(jnp.abs(psi) / 7.0, 1.0)


WU_POLYNOMIAL = (0.094, 0.0563, -0.0074)
"""Eq. 21's `f/mu = c1 psi + c2 psi^2 + c3 psi^3`, `(c1, c2, c3)`, fitted for `nu = 0.3`.

Value: `(0.094, 0.0563, -0.0074)`."""

WU_NU_RANGE = (0.0, 0.5)
"""The closed range of the Poisson ratio `nu` on which :class:`WuEtAl` is stated (Eq. 22–23):
isotropic elastic solids with `nu >= 0` (`kappa` in `[2/3, 1]`, `psi_crit` in `[5.5, 6]`).

Value: `(0.0, 0.5)`."""

_NU_HINT = (
    "Eq. 23's kappa is the contact stiffness ratio of isotropic elastic solids (nu <= 1/2); "
    "beyond, psi_crit (Eq. 22) falls to 0 at nu = 12/13 and the cubic of Eq. 21 (fitted for "
    "nu = 0.3) no longer reaches 1 there."
)


def _check_nu(nu):
    """`nu` checked against :data:`WU_NU_RANGE`: `ValueError` for a value known now (concrete,
    or an eager `grad`'s tracer), NaN for a traced entry outside."""
    lo, hi = WU_NU_RANGE
    now = value_now(nu)
    if now is not nu and now is not UNKNOWN:  # an eager grad: its value is known, so raise
        check_range("nu", now, lo, hi, hint=_NU_HINT, required=True)
    return check_range("nu", nu, lo, hi, hint=_NU_HINT, required=True)


@pytree
class WuEtAl(CollisionLaw):
    """Semi-analytical elastoplastic collision law of Wu et al. (Eq. 21–26).

    `f/mu = -0.0074 psi^3 + 0.0563 psi^2 + 0.094 psi` for `|psi| < psi_crit`, 1 beyond,
    with `psi_crit = (7 kappa - 1)/kappa` and `kappa = 2(1-nu)/(2-nu)` (Eq. 22–23). The
    polynomial was fitted for `nu = 0.3` (`psi_crit = 81/14 = 5.786`, where it reaches
    0.99528: `g` jumps by 0.47%).

    The domain `0 <= nu <= 1/2` (:data:`WU_NU_RANGE`): `kappa` of Eq. 23 is Mindlin's ratio of
    the initial tangential to normal contact stiffness of isotropic elastic solids, whose
    Poisson ratio cannot exceed 1/2. There `kappa` lies in `[2/3, 1]` and `psi_crit` in
    `[5.5, 6]`; the cubic stays in `[0, 0.9953]` (it is positive up to `psi = 9.02`), so `g`
    jumps to 1 at `psi_crit` by 0.76% (`nu = 0`) to 1.11% (`nu = 1/2`). The cubic increases
    up to its maximum 0.99530 at `psi = 5.802` (`psi_crit` for `nu = 0.284`); for smaller
    `nu` it falls by at most 2.9e-3 (to 0.9924 at `psi_crit = 6`, `nu = 0`) before the
    jump. :attr:`phi_prime_bound` (0.2011, the vertex of `g/psi` at `psi = 3.80`) holds:
    beyond `psi_crit`, `g/psi = 1/psi <= 1/5.5`. Above 1/2, Eq. 22–23 still give a number
    but describe no material: `psi_crit` falls to 0 at `nu = 12/13` (negative beyond, where
    Eq. 21 would be all sliding), and the cubic's value at `psi_crit` with it (0.243 at
    `nu = 0.9`: a jump of 76% to 1), so the law is refused there. Negative (auxetic) `nu`
    is refused too: the cubic was fitted for `nu = 0.3` and is not stated beyond `[0, 1/2]`.

    Parameters
    ----------
    mu, e_w : array_like
        As for :class:`RigidBody`.
    nu : array_like
        Poisson ratio, `0 <= nu <= 1/2` (default 0.3, the value Eq. 21 was fitted for);
        stored as a `jax.Array`. It moves `psi_crit` (Eq. 22–23) only: the polynomial of
        Eq. 21 stays the one fitted for `nu = 0.3`.

    Raises
    ------
    ValueError
        As for :class:`RigidBody`, and for a `nu` outside `[0, 1/2]` whose value is known
        (concrete, or a tracer of an eager `jax.grad`), or a non-numeric or complex `nu`,
        naming `nu` and its range. Under `jit`/`vmap` out-of-range entries become NaN instead,
        and so do :attr:`psi_crit` and `g` for a pytree rebuilt with such a `nu` (JAX rebuilds
        without the constructor): every `phi'` of that law is then NaN.
    """

    kind: ClassVar[str] = "wu"
    mu: jax.Array
    e_w: jax.Array
    nu: jax.Array = 0.3

    def __post_init__(self):
        super().__post_init__()
        object.__setattr__(self, "nu", _check_nu(self.nu))

    @property
    def psi_crit(self):
        """`psi_crit = (7 kappa - 1)/kappa`, `kappa = 2(1-nu)/(2-nu)` (Eq. 22–23); NaN for `nu`
        outside :data:`WU_NU_RANGE`."""
        nu = jnp.asarray(self.nu)
        kappa = 2.0 * (1.0 - nu) / (2.0 - nu)
        lo, hi = WU_NU_RANGE
        return nan_where(~((nu >= lo) & (nu <= hi)), (7.0 * kappa - 1.0) / kappa)

    @property
    def psi_breaks(self) -> tuple:
        """`(psi_crit,)`: where Eq. 21 jumps to 1."""
        return (self.psi_crit,)

    @property
    def psi_sat(self):
        """`psi_crit` (Eq. 22)."""
        return self.psi_crit

    @property
    def polynomial(self):
        """:data:`WU_POLYNOMIAL`, Eq. 21 (fitted for `nu = 0.3`)."""
        return WU_POLYNOMIAL

    @in_float32
    def g(self, psi):
        """Impulse ratio `f/mu` of Eq. 21, even in `psi`; NaN where `psi` or `psi_crit` is."""
        a = jnp.abs(psi)
        pc = self.psi_crit
        c1, c2, c3 = WU_POLYNOMIAL
        # the cubic evaluated at most at psi_crit: at huge psi it overflows and its zero
        # gradient in the discarded branch would be inf * 0 = NaN
        b = jnp.minimum(a, pc)
        poly = ((c3 * b + c2) * b + c1) * b
        nan = jnp.isnan(a) | jnp.isnan(pc)
        return jnp.where(a < pc, poly, nan_where(nan, 1.0))


_BY_NAME = {"rigid": RigidBody, "wu": WuEtAl}


def resolve_law(law: str | CollisionLaw) -> CollisionLaw:
    """The collision law meant by `law`: a name (`"rigid"`, `"wu"`) or a law instance.

    A name gives the law with `mu = e_w = 1` (and `nu = 0.3`): only its shape `g` matters
    when `k` is passed separately. An instance is returned as is; any object with `mu`,
    `e_w` and a method `g(psi)` counts as a user law.

    Parameters
    ----------
    law : {"rigid", "wu"} or collision law
        A law name, a :class:`CollisionLaw` instance, or any object with the attributes
        `mu`, `e_w` and a callable `g`.

    Returns
    -------
    CollisionLaw
        `RigidBody(1.0, 1.0)` or `WuEtAl(1.0, 1.0)` for a name; otherwise `law` itself
        (a duck-typed user law is returned unchanged, not wrapped).

    Raises
    ------
    ValueError
        For an unknown name or an object that is not a collision law.
    """
    if isinstance(law, str):
        if law not in _BY_NAME:
            raise ValueError(f"unknown law {law!r}; choose one of: 'rigid', 'wu'.")
        return _BY_NAME[law](1.0, 1.0)
    if isinstance(law, CollisionLaw):
        return law
    if callable(getattr(law, "g", None)) and hasattr(law, "mu") and hasattr(law, "e_w"):
        return law
    raise ValueError(
        f"unknown law {law!r}; pass 'rigid', 'wu', a RigidBody/WuEtAl instance, or a pytree "
        "with mu, e_w and an impulse-ratio method g(psi)."
    )


def law_kind(law: CollisionLaw) -> str:
    """`"rigid"`, `"wu"` or `"user"` for a resolved law."""
    return getattr(law, "kind", "user") if isinstance(law, CollisionLaw) else "user"
