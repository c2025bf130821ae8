"""Specularity coefficients: effective `phi'(r, k)` (Eq. 39–44), `phi` with spin (Eq. 45–46).

:func:`effective_specularity` resolves the law (:func:`jaxbc.collision.resolve_law`) and the
method (:func:`jaxbc.methods.as_method`: a method object, or a name; `"auto"` is
:func:`jaxbc.methods.auto_method`), enforces the method's range of `k`
(:meth:`jaxbc.methods.Method.check_k`) and evaluates it. :func:`phi_prime_in_range` is the
solvers' entry: no checks, and one derivative rule for every method (value and partials in one
pass, :meth:`jaxbc.methods.Method.partials`).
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
    value_now,
)
from jaxbc._src.methods.base import Method, as_method, resolve_kinematics
from jaxbc._src.tangents import is_zero as _is_zero

__all__ = [
    "effective_specularity",
    "normalised_slip",
    "specularity",
    "specularity_times_slip",
    "wall_law",
]


def _describe_law(law) -> str:
    return law if isinstance(law, str) else type(law).__name__


def wall_law(law, method):
    """`law`, or where it is `None` the method's default (:meth:`Method.default_law`): a wall
    model's own law, `"rigid"` for every other method."""
    if law is not None:
        return law
    return method.default_law() if isinstance(method, Method) else "rigid"


def _first(x) -> str:
    """The first entry of a value known now, for a message: 6 significant digits
    (`k = 1.995`, not `1.9949999999999999`)."""
    return f"{float(np.ravel(np.asarray(value_now(x)))[0]):.6g}"


def agreeing(name, given, own, law, what):
    """`given` (beside a law instance) checked against the instance's own value `own`: a
    mask, `True` where it is NaN or (traced) differs, for :func:`nan_where`.

    Raises
    ------
    ValueError
        Where the values are known now and differ beyond rounding (:func:`disagreement`).
    """
    bad = disagreement(given, own)
    if bad is True:
        g, o = _first(given), _first(own)
        if g == o:  # equal to 6 digits: show all of them
            g, o = (repr(float(np.ravel(np.asarray(value_now(x)))[0])) for x in (given, own))
        raise ValueError(
            f"{name} conflicts with law={_describe_law(law)}(...): {name} = {g} "
            f"given, the law's own {what} is {o}. Pass the "
            f"law instance alone (or with its own {name}), or law='rigid'/'wu' with {name}."
        )
    nan = jnp.isnan(jnp.asarray(given))
    return nan if bad is False else bad | nan


def law_and_k(law, k: ArrayLike | None):
    """The resolved law and `k`: `k` is given with a law name, taken from a law instance.

    A `k` given with a law instance must be the instance's own (to rounding): then the
    instance's `k` is used, NaN where the given one is NaN (or, traced, differs).

    Raises
    ------
    ValueError
        For `k` missing with a name, `k` given with an instance and known to differ from its
        own, or an unknown law.
    """
    law_obj = resolve_law(law)
    if isinstance(law, str):
        if k is None:
            raise ValueError(
                f"k is required when law is given by name ({law!r}); pass k = 3.5*mu*(1+e_w), "
                "or a law instance such as RigidBody(mu, e_w), which carries its own k."
            )
        return law_obj, k
    own = k_parameter(law_obj.mu, law_obj.e_w)
    if k is None:
        return law_obj, own
    check_number("k", k)
    bad = agreeing("k", k, own, law, "k = 3.5*mu*(1+e_w)")
    return law_obj, nan_where(bad, jnp.asarray(own, jnp.result_type(own, float)))


@in_float32
def effective_specularity(
    r: ArrayLike,
    k: ArrayLike | None = None,
    *,
    law: str | CollisionLaw | None = None,
    kinematics: str | None = None,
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
    law = wall_law(law, method)
    law_obj, k = law_and_k(law, k)
    kind = law_kind(law_obj)
    kinematics = resolve_kinematics(method, kinematics)
    m = as_method(method, kind, kinematics, nodes=nodes, phi0=phi0)
    m.check_wall(law_obj, k, isinstance(law, str))
    check_number("r", r)
    k = m.check_k(k, law_obj)
    r, k = as_float(r, k)
    if kind == "user":
        # not compiled here: a user law's checks (g finite, >= 0) raise in eager mode
        return _evaluate_impl(m, r, k, law_obj, kinematics)
    return _evaluate(m, r, k, law_obj, kinematics)


def _evaluate_impl(method: Method, r, k, law, kinematics):
    r, k = jnp.broadcast_arrays(r, k)
    if law_kind(law) != "user":
        law = jax.tree_util.tree_map(lambda a: jnp.asarray(a, r.dtype), law)
    # r = +-inf (Theta -> 0 with slip) is the limit 0 for every method, and k = inf (no
    # collision slides) the method's k_inf_limit (1/7 rigid); both are evaluated at finite
    # values and replaced, so that no method sees inf and gradients there are 0, not NaN.
    # r = k = inf has no limit (phi' depends on r/k there): NaN.
    r_inf = jnp.isinf(r)
    k_inf = jnp.isinf(k)
    phi = method.evaluate(jnp.where(r_inf, 0.0, r), jnp.where(k_inf, 1.0, k), law, kinematics)
    phi = jnp.where(r_inf, 0.0, phi)
    k_lim = nan_where(r_inf, method.k_inf_limit(law, kinematics, phi.dtype))
    phi = jnp.where(k_inf, k_lim, phi)
    # out-of-range k became NaN: it must stay NaN whatever guards a method has at k = 0
    return nan_where(jnp.isnan(r) | jnp.isnan(k), phi)


def phi_prime_in_range(method: Method, r, k, law, kinematics):
    """`phi'` without the argument checks (a solver's wall, validated once): NaN where `k`
    is outside the method's range, as :func:`effective_specularity` gives under `jit`.

    Differentiated by one rule for every method (`custom_jvp`): the value and `d phi'/dr`
    (and `d phi'/dk` only where `k` carries a tangent) in one pass of the method's
    :meth:`~jaxbc.methods.Method.partials`, with the limits at `r = +-inf` and `k = inf` set
    once. Where the method's own array parameters carry a tangent (`Fit.phi0`, a wall model's
    coefficients) the rule differentiates the plain evaluation instead.
    """
    k = method.mask_k(k, law)
    if law_kind(law) == "user":
        return _evaluate_impl(method, r, k, law, kinematics)
    r, k = jnp.broadcast_arrays(r, k)
    law = jax.tree_util.tree_map(lambda a: jnp.asarray(a, r.dtype), law)
    return _in_solver(kinematics, (method, law), r, k)


def _limits(method: Method, r, k, law, kinematics, with_r: bool, with_k: bool):
    """`(phi', d phi'/dr, d phi'/dk)` (`None` where not asked for) with `r = +-inf` (0),
    `k = inf` (the method's limit) and NaN input (NaN value) set here, once; the
    derivatives are 0 at those points, as differentiating :func:`_evaluate_impl` gives."""
    r_inf = jnp.isinf(r)
    k_inf = jnp.isinf(k)
    nan_in = jnp.isnan(r) | jnp.isnan(k)
    phi, dr, dk = method.partials(
        jnp.where(r_inf, 0.0, r), jnp.where(k_inf, 1.0, k), law, kinematics, with_r, with_k
    )
    k_lim = nan_where(r_inf, method.k_inf_limit(law, kinematics, phi.dtype))
    phi = jnp.where(k_inf, k_lim, jnp.where(r_inf, 0.0, phi))
    phi = nan_where(nan_in, phi)
    special = r_inf | k_inf | nan_in
    dr, dk = (None if d is None else jnp.where(special, 0.0, d) for d in (dr, dk))
    return phi, dr, dk


def _in_solver_value(kinematics, params, r, k):
    method, law = params
    return _limits(method, r, k, law, kinematics, False, False)[0]


_in_solver = jax.custom_jvp(_in_solver_value, nondiff_argnums=(0,))


def _in_solver_jvp(kinematics, primals, tangents):
    params, r, k = primals
    dparams, dr, dk = tangents
    method, law = params
    if not all(_is_zero(t) for t in jax.tree_util.tree_leaves(dparams)):
        # the method's (or law's) own parameters move: differentiate the evaluation itself
        def inst(t, x):
            return jnp.zeros_like(x) if _is_zero(t) else t

        ts = jax.tree_util.tree_map(inst, tangents, primals, is_leaf=_is_zero)
        plain = lambda p, r_, k_: _evaluate_impl(p[0], r_, k_, p[1], kinematics)  # noqa: E731
        return jax.jvp(plain, primals, ts)
    phi, pr, pk = _limits(method, r, k, law, kinematics, not _is_zero(dr), not _is_zero(dk))
    out = jnp.zeros_like(phi)
    if pr is not None:
        out = out + pr * dr
    if pk is not None:
        out = out + pk * dk
    return phi, out


_in_solver.defjvp(_in_solver_jvp, symbolic_zeros=True)


# Compiled once per method, law type, shape and dtype: eagerly, the few hundred operations of a
# method would each be dispatched. Inside a user's jit it is inlined.
_evaluate = jax.jit(_evaluate_impl, static_argnums=(4,))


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
        own = ", ".join(f"{n} = {_first(getattr(law, n))}" for n in given)
        raise ValueError(
            f"{' and '.join(known)} conflict{'s' if len(known) == 1 else ''} with "
            f"law={_describe_law(law)}(...), which carries its own mu and e_w ({own}). Pass "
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
    kinematics: str | None = None,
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
    kinematics: str | None = None,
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
