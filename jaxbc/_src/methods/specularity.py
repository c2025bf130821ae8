"""Specularity coefficients: effective ``phi'(r, k)`` (Eq. 39–44), ``phi`` with spin (Eq. 45–46).

``effective_specularity`` dispatches on ``(law, kinematics, method)`` through ``METHODS``, a
table that other modules extend (``register_method``). ``method="auto"`` takes the first
registered method of ``AUTO_ORDER`` available for the combination: the most accurate one.
"""

from __future__ import annotations

import functools
from collections.abc import Callable

import jax
import jax.numpy as jnp

from jaxbc._src.collision import CollisionLaw, RigidBody, WuEtAl, k_parameter
from jaxbc._src.domain import as_float, check_choice, check_range
from jaxbc._src.methods.correlations import phi_prime_fit, phi_prime_series
from jaxbc._src.methods.exact import phi_prime_exact

__all__ = [
    "AUTO_ORDER",
    "METHODS",
    "effective_specularity",
    "register_method",
    "specularity",
    "specularity_times_slip",
]

LAWS = ("rigid", "wu")
KINEMATICS = ("planar", "full")
AUTO_ORDER = ("exact", "quadrature", "surrogate", "fit", "series")

#: ``METHODS[(law_name, kinematics)][method] = fn(r, k, law, **options) -> phi'``.
METHODS: dict[tuple[str, str], dict[str, Callable]] = {(a, b): {} for a in LAWS for b in KINEMATICS}


def register_method(law_name: str, kinematics: str, method: str, fn: Callable) -> None:
    """Make ``fn(r, k, law, **options)`` available as ``method`` for ``(law_name, kinematics)``.

    ``law_name`` is ``"rigid"``, ``"wu"`` or ``"user"`` (any other collision-law pytree).
    """
    METHODS.setdefault((law_name, kinematics), {})[method] = fn


register_method("rigid", "planar", "exact", lambda r, k, law, **_: phi_prime_exact(r, k))
register_method("rigid", "planar", "series", lambda r, k, law, **_: phi_prime_series(r, k))
register_method(
    "rigid", "planar", "fit", lambda r, k, law, phi0=None, **_: phi_prime_fit(r, k, phi0)
)


_DEFAULT_LAWS = {"rigid": lambda: RigidBody(1.0, 1.0), "wu": lambda: WuEtAl(1.0, 1.0)}


def _law_name(law) -> str:
    if isinstance(law, str):
        return check_choice("law", law, LAWS)
    if isinstance(law, RigidBody):
        return "rigid"
    if isinstance(law, WuEtAl):
        return "wu"
    if isinstance(law, CollisionLaw) or callable(getattr(law, "g", None)):
        return "user"
    raise ValueError(
        f"unknown law {law!r}; pass 'rigid', 'wu', a RigidBody/WuEtAl instance, "
        "or a pytree with an impulse-ratio method g(psi)."
    )


def _resolve(law_name: str, kinematics: str, method: str) -> tuple[str, Callable]:
    check_choice("kinematics", kinematics, KINEMATICS)
    table = METHODS.get((law_name, kinematics), {})
    if method == "auto":
        for m in AUTO_ORDER:
            if m in table:
                return m, table[m]
    elif method in table:
        return method, table[method]
    available = [
        f"law={ln!r}, kinematics={kn!r}: " + ", ".join(sorted(t))
        for (ln, kn), t in sorted(METHODS.items())
        if t
    ]
    known = sorted({m for t in METHODS.values() for m in t} | {"auto"})
    if method not in known:
        raise ValueError(f"unknown method {method!r}; choose one of {known}.")
    raise ValueError(
        f"method {method!r} is not available for law={law_name!r}, kinematics={kinematics!r}. "
        "Available: " + "; ".join(available) + "."
    )


def effective_specularity(
    r, k=None, *, law="rigid", kinematics="planar", method="auto", nodes=None, phi0=None
):
    r"""Effective specularity coefficient ``phi'(r, k)`` (Eq. 39–41, docs/model.md).

    The tangential momentum given to a flat wall per collision, averaged over the particles that
    approach it under an isotropic Maxwellian, divided by ``m u``.

    Parameters
    ----------
    r : array_like
        Normalised slip ``u / sqrt(3 Theta)``. ``phi'`` is even in ``r``; ``r = +-inf``
        (``Theta -> 0``) gives the limit 0.
    k : array_like, optional
        ``k = (7/2) mu (1 + e_n) >= 0``. May be omitted when ``law`` is a law instance, whose
        ``k`` is then used. ``r`` and ``k`` broadcast.
    law : {"rigid", "wu"} or collision law pytree
        Collision law (:class:`~jaxbc.RigidBody`, :class:`~jaxbc.WuEtAl` or a user law).
    kinematics : {"planar", "full"}
        ``"planar"``: the paper's step ``|(u + C_y, C_z)| ~ |u + C_y|`` (Eq. 40);
        ``"full"``: without it.
    method : str
        ``"exact"`` (closed form, rigid/planar), ``"series"`` (Eq. 42/A5, as printed; ``k < 1``
        only), ``"fit"`` (Eq. 43 with Eq. 44 or ``phi0``; agrees with MFiX ``PHIP_JJ``), or
        ``"auto"``: the most accurate available. An unavailable combination raises
        ``ValueError`` listing what is available.
    nodes : int, optional
        Quadrature nodes, for quadrature-based methods.
    phi0 : array_like, optional
        ``phi'_0`` for ``method="fit"`` (MFiX's ``PHIP0``); default Eq. 44.

    Returns
    -------
    jax.Array
        ``phi'`` in the floating dtype of the inputs.

    Raises
    ------
    ValueError
        For concrete ``k < 0``, an unknown law, kinematics or method, or an unavailable
        combination. Under ``jit``, entries with ``k < 0`` give NaN.
    """
    name = _law_name(law)
    if k is None:
        if isinstance(law, str):
            raise ValueError("k is required when law is given by name; pass k = 3.5*mu*(1+e_n).")
        k = law.k
    _, fn = _resolve(name, kinematics, method)
    k = check_range("k", k, 0.0)
    r, k = as_float(r, k)
    # A law given by name: an instance with its default shape (only g matters; k is passed).
    law_obj = _DEFAULT_LAWS[name]() if isinstance(law, str) else law
    if name == "user":
        # Not compiled here: a user law's checks (g finite, >= 0) raise in eager mode.
        options = {} if nodes is None else {"nodes": nodes}
        return fn(r, k, law_obj, **options)
    return _compiled(fn, nodes)(r, k, law_obj, phi0)


@functools.cache
def _compiled(fn, nodes):
    """``fn`` compiled once per shape: eagerly, its operations would each be dispatched."""
    options = {} if nodes is None else {"nodes": nodes}

    def call(r, k, law, phi0):
        extra = {} if phi0 is None else {"phi0": phi0}
        return fn(r, k, law, **options, **extra)

    return jax.jit(call)


def _normalised_slip(u, theta):
    """``u / sqrt(3 Theta)``, with ``Theta = 0`` giving ``+-inf`` (0 when ``u = 0``)."""
    pos = theta > 0
    root = jnp.sqrt(3.0 * jnp.where(pos, theta, 1.0))
    at_zero = jnp.where(u == 0, 0.0, jnp.sign(u) * jnp.inf)
    return jnp.where(pos, u / root, jnp.where(theta == 0, at_zero, jnp.nan))  # NaN stays NaN


def _check_wall(theta, mu, e_w, d_p):
    theta = check_range("theta", theta, 0.0)
    mu = check_range("mu", mu, 0.0)
    e_w = check_range("e_w", e_w, 0.0, 1.0)
    d_p = check_range("d_p", d_p, 0.0, lo_open=True)
    return theta, mu, e_w, d_p


def _spin_and_phi_prime(u_slip, theta, mu, e_w, d_p, dudn, law, method):
    """Return ``(u, phi'(u / sqrt(3 Theta), k))`` with ``u`` the contact-corrected slip."""
    theta, mu, e_w, d_p = _check_wall(theta, mu, e_w, d_p)
    if (d_p is None) != (dudn is None):
        raise ValueError("the spin correction needs both d_p and dudn (or neither).")
    u_slip, theta, mu, e_w = as_float(u_slip, theta, mu, e_w)
    u = u_slip
    if d_p is not None:
        u = u_slip - 0.25 * jnp.asarray(d_p, u.dtype) * jnp.asarray(dudn, u.dtype)
    k = k_parameter(mu, e_w)
    return u, effective_specularity(_normalised_slip(u, theta), k, law=law, method=method)


def specularity_times_slip(
    u_slip, theta, *, mu, e_w, d_p=None, dudn=None, law="rigid", method="auto"
):
    r"""``phi * u_slip``, finite everywhere, ``u_slip = 0`` with spin included.

    With spin (Eq. 45–46) ``phi u_sl = phi'(u / sqrt(3 Theta)) u`` where
    ``u = u_sl - (d_p/4) du_sl/dn``; without it ``phi'(u_sl / sqrt(3 Theta)) u_sl``. This is the
    product the wall stress (Eq. 27, 30) needs. Arguments as for :func:`specularity`.
    """
    u, phi_p = _spin_and_phi_prime(u_slip, theta, mu, e_w, d_p, dudn, law, method)
    return phi_p * u


def specularity(u_slip, theta, *, mu, e_w, d_p=None, dudn=None, law="rigid", method="auto"):
    r"""Specularity coefficient ``phi`` of the Johnson–Jackson conditions (Eq. 41, 45–46).

    Without spin ``phi = phi'(r, k)`` with ``r = u_sl / sqrt(3 Theta)`` and
    ``k = (7/2) mu (1 + e_w)``. With the mean spin ``omega = (1/2) du_sl/dn`` (Eq. 45)
    ``phi = (1 - R/(2 u_sl) du_sl/dn) phi'(u/sqrt(3 Theta), k)``, ``u = u_sl - R omega``
    (Eq. 46), which diverges as ``u_sl -> 0`` while ``phi u_sl`` stays finite: use
    :func:`specularity_times_slip` (or the wall terms in :mod:`jaxbc.boundary`) for stresses.

    Parameters
    ----------
    u_slip : array_like
        Slip velocity of the particles relative to the wall (a signed component), m/s.
    theta : array_like
        Granular temperature at the wall, ``Theta >= 0`` (m^2/s^2).
    mu : array_like
        Particle–wall friction coefficient, ``mu >= 0``.
    e_w : array_like
        Particle–wall normal restitution coefficient, ``0 <= e_w <= 1``.
    d_p : array_like, optional
        Particle diameter ``> 0`` (m); with ``dudn`` enables the spin correction.
    dudn : array_like, optional
        Normal gradient of the slip velocity at the wall, ``d u_sl / dn`` (1/s).
    law : {"rigid", "wu"} or collision law pytree
        Collision law for ``phi'``.
    method : str
        Method for ``phi'`` (see :func:`effective_specularity`).

    Returns
    -------
    jax.Array
        ``phi``. With spin and ``u_slip = 0`` it is ``+-inf`` (or NaN if also ``u = 0``).
    """
    u, phi_p = _spin_and_phi_prime(u_slip, theta, mu, e_w, d_p, dudn, law, method)
    if d_p is None:
        return phi_p
    return phi_p * u / jnp.asarray(u_slip, u.dtype)
