"""Evaluating a method: law and `k` resolved, the limits set in one place, one derivative rule.

:func:`call` is what calling a :class:`~jaxbc.methods.Method` does, and so what
:func:`jaxbc.effective_specularity` does once it has resolved the method: it resolves the law
and `k` (:func:`law_and_k`) and the kinematics, enforces the method's range of `k`
(:meth:`~jaxbc.methods.Method.check_k`) and evaluates it through :func:`with_limits`, the one
place where `r = +-inf` (the limit 0), `k = inf` (the method's
:meth:`~jaxbc.methods.Method.k_inf_limit`) and NaN input are set. :func:`phi_prime_in_range` is
the solvers' entry: no checks, and one derivative rule for every method (value and partials in
one pass, :meth:`~jaxbc.methods.Method.partials`).

This module knows methods only through their interface, so that the method classes
(`base.py`) import it and it imports none of them.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np
from jax.typing import ArrayLike

from jaxbc._src.collision import k_parameter, law_kind, resolve_law
from jaxbc._src.domain import (
    as_float,
    check_arrays,
    check_number,
    disagreement,
    nan_where,
    value_now,
)
from jaxbc._src.kinematics import Kinematics
from jaxbc._src.tangents import is_zero as _is_zero

__all__ = [
    "agreeing",
    "call",
    "law_and_k",
    "phi_prime_in_range",
    "resolve_kinematics",
    "wall_law",
    "with_limits",
]


def describe_law(law) -> str:
    return law if isinstance(law, str) else type(law).__name__


def wall_law(law, method):
    """`law`, or where it is `None` the method's default (:meth:`Method.default_law`): a wall
    model's own law, `"rigid"` for every other method."""
    if law is not None:
        return law
    return "rigid" if isinstance(method, str) else method.default_law()


def first_value(x) -> str:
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
        g, o = first_value(given), first_value(own)
        if g == o:  # equal to 6 digits: show all of them
            g, o = (repr(float(np.ravel(np.asarray(value_now(x)))[0])) for x in (given, own))
        raise ValueError(
            f"{name} conflicts with law={describe_law(law)}(...): {name} = {g} "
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


def resolve_kinematics(method, kinematics: str | None) -> str:
    """`kinematics`, or the one the method is tied to (a wall model's), or `"planar"`.

    Parameters
    ----------
    method : str or Method
        The method asked for.
    kinematics : {"planar", "full"} or None
        The kinematics asked for (`None`: not given).

    Returns
    -------
    str
        The kinematics to use.

    Raises
    ------
    ValueError
        If `kinematics` conflicts with the method's own (a wall model built for the other).
    """
    own = None if isinstance(method, str) else method.own_kinematics()
    if own is None:
        return "planar" if kinematics is None else kinematics
    if kinematics is not None and kinematics != own:
        raise ValueError(
            f"kinematics={kinematics!r} conflicts with the method, built for {own!r} kinematics."
        )
    return own


def call(method, r, k=None, law=None, kinematics: Kinematics | None = None) -> jax.Array:
    """`phi'(r, k)` by `method` (a method object) with every check of
    :func:`jaxbc.effective_specularity`: what calling the method does.

    Raises
    ------
    ValueError
        As :func:`jaxbc.effective_specularity`.
    """
    check_arrays(r=r, k=k, optional=("k",))
    law = wall_law(law, method)
    law_obj, k = law_and_k(law, k)
    kinematics = resolve_kinematics(method, kinematics)
    method.require(law_kind(law_obj), kinematics)
    method.check_wall(k, law_obj, isinstance(law, str))
    check_number("r", r)
    k = method.check_k(k, law_obj)
    r, k = as_float(r, k)
    if law_kind(law_obj) == "user":
        # not compiled here: a user law's checks (g finite, >= 0) raise in eager mode
        return _evaluate_impl(method, r, k, law_obj, kinematics)
    return _evaluate(method, r, k, law_obj, kinematics)


def _evaluate_impl(method, r, k, law, kinematics):
    r, k = jnp.broadcast_arrays(r, k)
    if law_kind(law) != "user":
        law = jax.tree_util.tree_map(lambda a: jnp.asarray(a, r.dtype), law)
    return with_limits(method, r, k, law, kinematics)[0]


def phi_prime_in_range(method, r, k, law, kinematics):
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


def with_limits(method, r, k, law, kinematics, with_r=False, with_k=False, *, solver=False):
    """`(phi', d phi'/dr, d phi'/dk)` (`None` where not asked for) with the limits set here,
    once, for every method: `r = +-inf` (`Theta -> 0` with slip) is 0, `k = inf` (no
    collision slides) the method's :meth:`~jaxbc.methods.Method.k_inf_limit` (NaN at
    `r = +-inf` too: no joint limit), NaN input NaN. Both limits are evaluated at finite
    stand-ins and replaced, so that no method sees `inf`; the derivatives are 0 there.
    `solver`: the solvers' program (:meth:`~jaxbc.methods.Method.partials`) also for the
    value alone, not :meth:`~jaxbc.methods.Method.evaluate`."""
    r_inf = jnp.isinf(r)
    k_inf = jnp.isinf(k)
    nan_in = jnp.isnan(r) | jnp.isnan(k)
    r_, k_ = jnp.where(r_inf, 0.0, r), jnp.where(k_inf, 1.0, k)
    if solver or with_r or with_k:
        phi, dr, dk = method.partials(r_, k_, law, kinematics, with_r, with_k)
    else:
        phi, dr, dk = method.evaluate(r_, k_, law, kinematics), None, None
    k_lim = nan_where(r_inf, method.k_inf_limit(law, kinematics, phi.dtype))
    phi = jnp.where(k_inf, k_lim, jnp.where(r_inf, 0.0, phi))
    phi = nan_where(nan_in, phi)
    special = r_inf | k_inf | nan_in
    dr, dk = (None if d is None else jnp.where(special, 0.0, d) for d in (dr, dk))
    return phi, dr, dk


def _in_solver_value(kinematics, params, r, k):
    method, law = params
    return with_limits(method, r, k, law, kinematics, solver=True)[0]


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
    with_r, with_k = not _is_zero(dr), not _is_zero(dk)
    phi, pr, pk = with_limits(method, r, k, law, kinematics, with_r, with_k, solver=True)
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
