"""Specularity coefficients: effective `phi'(r, k)` (Eq. 39–44), `phi` with spin (Eq. 45–46).

:func:`effective_specularity` resolves the method (:func:`jaxbc.methods.as_method`: a method
object, or a name; `"auto"` is :func:`jaxbc.methods.auto_method`) and calls it: the checks and
the evaluation are those of every method (:mod:`jaxbc._src.methods.evaluation`).
"""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np
from jax.typing import ArrayLike

from jaxbc._src.collision import CollisionLaw, k_parameter, law_kind, resolve_law
from jaxbc._src.domain import (
    as_float,
    check_arrays,
    check_number,
    check_range,
    disagreement,
    in_float32,
    nan_where,
)
from jaxbc._src.kinematics import Kinematics
from jaxbc._src.methods.base import Method, Quadrature, as_method
from jaxbc._src.methods.evaluation import (
    describe_law,
    first_value,
    resolve_kinematics,
    wall_law,
)

__all__ = [
    "effective_specularity",
    "phi_prime_quadrature",
    "normalised_slip",
    "specularity",
    "specularity_times_slip",
    "wall_law",
]


@in_float32
def effective_specularity(
    r: ArrayLike,
    k: ArrayLike | None = None,
    *,
    law: str | CollisionLaw | None = None,
    kinematics: Kinematics | None = None,
    method: str | Method = "auto",
    nodes: int | None = None,
    phi0: ArrayLike | None = None,
) -> jax.Array:
    r"""Effective specularity coefficient `phi'(r, k)` (Eq. 39–41, docs/model.md).

    The tangential momentum given to a flat wall per collision, averaged over the particles that
    approach it under an isotropic Maxwellian, divided by `m u`.

    Parameters
    ----------
    r : array_like
        Normalised slip `u / sqrt(3 Theta)`. `phi'` is even in `r`; `r = +-inf`
        (`Theta -> 0`) gives the limit 0, except with `k = inf` (no joint limit: NaN). NaN
        propagates.
    k : array_like, optional
        `k = (7/2) mu (1 + e_w) >= 0`, with `law` given by name. A law instance carries its
        own `k` (`law.k`): then leave `k` out, or give that same `k` (to rounding; another
        is an error). `r` and `k` broadcast. `k = inf` (a wall on which no collision
        slides) gives the limit `g'(0)` of the law (`1/7` rigid, `0.094` Wu; `phi0` for
        `Fit(phi0=...)`; NaN for a user law).
    law : {"rigid", "wu"} or collision law pytree, optional
        Collision law: :class:`~jaxbc.RigidBody`, :class:`~jaxbc.WuEtAl` or a user law (a
        pytree with `mu`, `e_w` and `g(psi)`). By name, only the law's shape is used
        (`nu = 0.3` for Wu et al.). Default: the method's own law (a wall model's, which
        carries its `k`), `"rigid"` for every other method.
    kinematics : {"planar", "full"}, optional
        `"planar"`: the paper's step `|(u + C_y, C_z)| ~ |u + C_y|` (Eq. 40);
        `"full"`: without it. Default: the method's own (a wall model's), else `"planar"`.
    method : str or jaxbc.methods.Method
        A method object or its name:

        * `"exact"` / :class:`~jaxbc.methods.Exact`: closed form, rigid law, planar step,
          all `k >= 0`; exact to rounding.
        * `"quadrature"` / :class:`~jaxbc.methods.Quadrature`: any law, both kinematics,
          all `k >= 0`; at the default nodes 6.9e-12 (rigid planar), 3.2e-12 (Wu
          planar), 2.5e-10 (full kinematics).
        * `"surrogate"` / :class:`~jaxbc.methods.Surrogate`: smooth fitted expression,
          planar, rigid (all `k`; 5.3e-4 for `0.01 <= k <= 10`, 3.3e-3 to `k = 1000`)
          or Wu et al. (`k <= 10`, `nu = 0.3`; 9.9e-4 for `0.01 <= k <= 10`, 1.02e-3 as
          `k -> 0`).
        * `"fit"` / :class:`~jaxbc.methods.Fit`: Eq. 43 with Eq. 44 (`k <= 10`) or a
          given `phi0`, rigid, planar; MFiX's `PHIP_JJ`; 7e-2.
        * `"series"` / :class:`~jaxbc.methods.Series`: Eq. 42/A5, rigid, planar, `k < 1`.
        * `"auto"` (:func:`~jaxbc.methods.auto_method`): `"exact"` for the rigid law with
          the planar step, `"quadrature"` otherwise.
        * a :class:`~jaxbc.WallModel` (:func:`jaxbc.wall_model`): one wall's `phi'(r)`,
          for that wall's law (and `k`) and kinematics only.
    nodes : int, optional
        Quadrature nodes; only with `method="quadrature"` (or `"auto"` where it picks
        quadrature).
    phi0 : array_like, optional
        `phi'_0` for `method="fit"` (MFiX's `PHIP0`), `0 <= phi0 <= 1/7`; default
        Eq. 44.

    Returns
    -------
    jax.Array
        `phi'` in the floating dtype of the inputs.

    Raises
    ------
    ValueError
        For a non-numeric `r` or `k`; concrete `k` outside the method's range (`k < 0`
        for every method; `k > 10` for `"fit"` without `phi0` and the Wu surrogate;
        `k >= 1` for `"series"`), naming the method to use instead; a Wu et al. law with
        `nu != 0.3` for `"surrogate"` (fitted there only); `k` given together
        with a law instance and not its own, or omitted with a law name; an unknown law,
        kinematics or method; a method that does not support the law or kinematics; an
        option (`nodes`, `phi0`)
        the method does not take, `nodes` not a shipped rule size, a concrete `phi0`
        outside `[0, 1/7]`; in eager mode, a user law whose `g` is not finite or is
        negative at the quadrature points. Under `jit`, entries with `k` outside the
        range, a surrogate's Wu law with `nu != 0.3`, where a user law's `g` is invalid, or
        where a :class:`~jaxbc.methods.Fit`'s `phi0` is outside `[0, 1/7]`, give NaN.
    """
    check_arrays(r=r, k=k, phi0=phi0, optional=("k", "phi0"))
    kind = law_kind(resolve_law(wall_law(law, method)))
    m = as_method(method, kind, resolve_kinematics(method, kinematics), nodes=nodes, phi0=phi0)
    return m(r, k, law=law, kinematics=kinematics)


@in_float32
def phi_prime_quadrature(r, k=None, *, law="rigid", kinematics="planar", nodes=None):
    r"""Effective specularity coefficient `phi'(r, k)` by quadrature (Eq. 39–41, docs/model.md).

    Works for the rigid-body law (Eq. 15–19), the law of Wu et al. (Eq. 21–23) and any user law
    with an impulse-ratio method `g(psi)`, with the paper's planar step (Eq. 40) or the full
    kinematics. Differentiable in `r`, `k` and the law's parameters. The same as
    `effective_specularity(r, k, law=law, kinematics=kinematics, method=Quadrature(nodes))`.

    Parameters
    ----------
    r : array_like
        Normalised slip `u / sqrt(3 Theta)` (`phi'` is even in `r`; `+-inf` gives 0).
    k : array_like, optional
        `k = (7/2) mu (1 + e_w) >= 0` (Eq. 15), with `law` given by name; a law instance
        carries its own `k` (passing both is an error).
    law : {"rigid", "wu"} or collision law pytree
        A user law may also define `psi_breaks` (ascending `psi` where `g` is not smooth)
        and `psi_sat` (`g = 1` for `psi >= psi_sat`); both speed up and sharpen the rule.
    kinematics : {"planar", "full"}
        With or without the planar step `|(u + C_y, C_z)| ~ |u + C_y|` of Eq. 40.
    nodes : int, optional
        Nodes of the outer (and, where used, of each inner) rule; one of
        :data:`QUADRATURE_SIZES`. Default :data:`DEFAULT_NODES`.

    Returns
    -------
    jax.Array
        `phi'` in the floating dtype of `r` and `k`.

    Raises
    ------
    ValueError
        For `nodes` not shipped, concrete `k < 0`, `k` given with a law instance, or
        (eager mode) a user law whose `g` is not finite or negative at the quadrature points;
        under `jit` such entries are NaN.
    """
    return effective_specularity(
        r, k, law=law, kinematics=kinematics, method=Quadrature(nodes=nodes)
    )


def slip_over_root(u, theta):
    """`u / sqrt(3 Theta)`, with `Theta = 0` giving `+-inf` (0 when `u = 0`)."""
    pos = theta > 0
    root = jnp.sqrt(3.0 * jnp.where(pos, theta, 1.0))
    at_zero = jnp.where(u == 0, 0.0, jnp.copysign(jnp.inf, u))  # not sign(u) inf: 0 inf = NaN
    r = jnp.where(pos, u / root, at_zero)
    return nan_where(jnp.isnan(u) | ~(theta >= 0), r)  # NaN stays NaN


def _contact_slip(u_slip, theta, d_p, dudn):
    """Checked `(u, theta)`: `u = u_sl - (d_p/4) du_sl/dn` with spin (Eq. 45–46)."""
    check_number("u_slip", u_slip)
    check_number("dudn", dudn)
    theta = check_range("theta", theta, 0.0)
    d_p = check_range("d_p", d_p, 0.0, lo_open=True)
    if (d_p is None) != (dudn is None):
        raise ValueError("the spin correction needs both d_p and dudn (or neither).")
    u_slip, theta = as_float(u_slip, theta)
    u = u_slip
    if d_p is not None:
        u = u_slip - 0.25 * jnp.asarray(d_p, u.dtype) * jnp.asarray(dudn, u.dtype)
    return u, theta


@in_float32
def normalised_slip(
    u_slip: ArrayLike,
    theta: ArrayLike,
    *,
    d_p: ArrayLike | None = None,
    dudn: ArrayLike | None = None,
) -> jax.Array:
    r"""Normalised slip `r = u / sqrt(3 Theta)` at which `phi'` is evaluated (Eq. 41, 46).

    `u = u_sl` without spin, `u = u_sl - (d_p/4) du_sl/dn` with it (Eq. 45–46). `Theta = 0`
    gives `r = +-inf` (`phi' = 0`) for `u != 0` and `r = 0` for `u = 0`.

    Parameters
    ----------
    u_slip : array_like
        Slip velocity (signed component along the wall), m/s.
    theta : array_like
        Granular temperature at the wall, `Theta >= 0` (m^2/s^2).
    d_p, dudn : array_like, optional
        Particle diameter `> 0` (m) and `d u_sl / dn` (1/s), both or neither (spin).

    Returns
    -------
    jax.Array
        `r`, signed like `u`.

    Raises
    ------
    ValueError
        For non-numeric input, concrete `theta < 0` or `d_p <= 0`, or only one of `d_p`,
        `dudn`. Under `jit` such entries give NaN.
    """
    check_arrays(u_slip=u_slip, theta=theta, d_p=d_p, dudn=dudn, optional=("d_p", "dudn"))
    u, theta = _contact_slip(u_slip, theta, d_p, dudn)
    return slip_over_root(u, theta)


def _wall_k(mu, e_w, law):
    """`k` for a wall: from `mu` and `e_w` with a law name; with a law instance its own `k`
    where given values agree with its own (NaN where they are NaN or, traced, differ), `None`
    when none is given."""
    if isinstance(law, str):
        if mu is None or e_w is None:
            raise ValueError(
                f"mu and e_w are required with law={law!r}; or pass a law instance such as "
                "RigidBody(mu, e_w), which carries them."
            )
        mu = check_range("mu", mu, 0.0)
        e_w = check_range("e_w", e_w, 0.0, 1.0)
        return k_parameter(mu, e_w)
    given = {"mu": mu, "e_w": e_w}
    given = {n: v for n, v in given.items() if v is not None}
    if not given:
        return None
    hi = {"mu": np.inf, "e_w": 1.0}
    given = {n: check_range(n, v, 0.0, hi[n]) for n, v in given.items()}
    bad = {n: disagreement(v, getattr(law, n)) for n, v in given.items()}
    known = [n for n, b in bad.items() if b is True]
    if known:
        own = ", ".join(f"{n} = {first_value(getattr(law, n))}" for n in given)
        raise ValueError(
            f"{' and '.join(known)} conflict{'s' if len(known) == 1 else ''} with "
            f"law={describe_law(law)}(...), which carries its own mu and e_w ({own}). Pass "
            "the law instance alone (or with its own values), "
            "or law='rigid'/'wu' with mu and e_w."
        )
    mask = False
    for n, v in given.items():
        b = bad[n]
        mask = mask | jnp.isnan(jnp.asarray(v)) | (False if b is False else b)
    return nan_where(mask, k_parameter(law.mu, law.e_w))


def _check_wall_arrays(u_slip, theta, mu, e_w, d_p, dudn):
    """Numeric, non-`None` `u_slip` and `theta`; all broadcasting (names in the errors)."""
    check_arrays(
        u_slip=u_slip,
        theta=theta,
        mu=mu,
        e_w=e_w,
        d_p=d_p,
        dudn=dudn,
        optional=("mu", "e_w", "d_p", "dudn"),
    )


def _spin_and_phi_prime(u_slip, theta, mu, e_w, d_p, dudn, law, method, kinematics):
    """Return `(u, phi'(u / sqrt(3 Theta), k))` with `u` the contact-corrected slip."""
    law = wall_law(law, method)
    k = _wall_k(mu, e_w, law)
    u, theta = _contact_slip(u_slip, theta, d_p, dudn)
    r = slip_over_root(u, theta)
    if k is not None:
        r, k = as_float(r, k)  # python-float mu, e_w follow the dtype of the slip
    return u, effective_specularity(r, k, law=law, method=method, kinematics=kinematics)


@in_float32
def specularity_times_slip(
    u_slip: ArrayLike,
    theta: ArrayLike,
    *,
    mu: ArrayLike | None = None,
    e_w: ArrayLike | None = None,
    d_p: ArrayLike | None = None,
    dudn: ArrayLike | None = None,
    law: str | CollisionLaw | None = None,
    method: str | Method = "auto",
    kinematics: Kinematics | None = None,
) -> jax.Array:
    r"""`phi * u_slip`, finite everywhere, `u_slip = 0` with spin included.

    With spin (Eq. 45–46) `phi u_sl = phi'(u / sqrt(3 Theta)) u` where
    `u = u_sl - (d_p/4) du_sl/dn`; without it `phi'(u_sl / sqrt(3 Theta)) u_sl`. This is the
    product the wall stress (Eq. 27, 30) needs.

    Parameters
    ----------
    u_slip, theta, mu, e_w, d_p, dudn, law, method, kinematics
        As for :func:`specularity`.

    Returns
    -------
    jax.Array
        `phi u_slip` (m/s).

    Raises
    ------
    ValueError
        As for :func:`specularity`.
    """
    _check_wall_arrays(u_slip, theta, mu, e_w, d_p, dudn)
    u, phi_p = _spin_and_phi_prime(u_slip, theta, mu, e_w, d_p, dudn, law, method, kinematics)
    return phi_p * u


@in_float32
def specularity(
    u_slip: ArrayLike,
    theta: ArrayLike,
    *,
    mu: ArrayLike | None = None,
    e_w: ArrayLike | None = None,
    d_p: ArrayLike | None = None,
    dudn: ArrayLike | None = None,
    law: str | CollisionLaw | None = None,
    method: str | Method = "auto",
    kinematics: Kinematics | None = None,
) -> jax.Array:
    r"""Specularity coefficient `phi` of the Johnson–Jackson conditions (Eq. 41, 45–46).

    Without spin `phi = phi'(r, k)` with `r = u_sl/sqrt(3 Theta)` and
    `k = (7/2) mu (1 + e_w)`. With the mean spin `omega = (1/2) du_sl/dn` (Eq. 45)
    `phi = (1 - R/(2 u_sl) du_sl/dn) phi'(u/sqrt(3 Theta), k)`, `u = u_sl - R omega`
    (Eq. 46), which diverges as `u_sl -> 0` while `phi u_sl` stays finite: use
    :func:`specularity_times_slip` (or the wall terms in :mod:`jaxbc.boundary`) for stresses.

    Parameters
    ----------
    u_slip : array_like
        Slip velocity of the particles relative to the wall (a signed component), m/s.
    theta : array_like
        Granular temperature at the wall, `Theta >= 0` (m^2/s^2).
    mu : array_like, optional
        Particle–wall friction coefficient, `0 <= mu <= inf` (`mu = inf`: the wall on which
        no collision slides, `phi' = g'(0)`, 1/7 for the rigid body); required with a law
        name. With a law instance (a wall model's own law included) leave it out or give the
        law's own value (to rounding; another is an error).
    e_w : array_like, optional
        Particle–wall normal restitution coefficient, `0 <= e_w <= 1`; required with a law
        name; with a law instance as `mu`.
    d_p : array_like, optional
        Particle diameter `> 0` (m); with `dudn` enables the spin correction.
    dudn : array_like, optional
        Normal gradient of the slip velocity at the wall, `d u_sl / dn` (1/s).
    law : {"rigid", "wu"} or collision law pytree, optional
        Collision law for `phi'`. A law instance carries `mu` and `e_w`. Default: the
        method's own law (a wall model's: `specularity(u, theta, method=model)`), else
        `"rigid"`.
    method : str or jaxbc.methods.Method
        Method for `phi'` (see :func:`effective_specularity`).
    kinematics : {"planar", "full"}, optional
        As for :func:`effective_specularity`.

    Returns
    -------
    jax.Array
        `phi`. With spin and `u_slip = 0` it is `+-inf` (or NaN if also `u = 0`).

    Raises
    ------
    ValueError
        For non-numeric input, concrete values out of range (`theta < 0`, `mu < 0`, `e_w`
        outside `[0, 1]`, `d_p <= 0`), `mu`/`e_w` missing with a law name or given with
        a law instance whose own values differ, only one of `d_p`/`dudn`, or anything
        :func:`effective_specularity` refuses. Under `jit` such entries give NaN.
    """
    _check_wall_arrays(u_slip, theta, mu, e_w, d_p, dudn)
    u, phi_p = _spin_and_phi_prime(u_slip, theta, mu, e_w, d_p, dudn, law, method, kinematics)
    if d_p is None:
        return phi_p
    return phi_p * u / jnp.asarray(u_slip, u.dtype)
