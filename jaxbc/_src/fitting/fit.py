r"""Gradient fitting of working expressions for `phi'` (optax), and the refit of Eq. 44.

Any parametric working expression `model(r, k, params) -> phi'` (`params` any pytree of
arrays) can be fitted to `phi'` from any law, kinematics and method of
:func:`jaxbc.effective_specularity` with :func:`fit`. The loss is a relative (or absolute) error
norm over the sample points; `p = 2` is least squares and a schedule of growing `p`
(:data:`MINIMAX_SCHEDULE`) drives the fit towards the smallest *maximum* error. The optimiser is
optax's L-BFGS (with its zoom line search) or Adam; the whole run is one compiled `lax.scan`,
seeded and deterministic.

:func:`refit_eq44` refits the seven coefficients of Eq. 44 (the polynomial for
`phi'_0(k) = phi'(0, k)`) against the exact `phi'_0 = 2 atan(k) / (7 pi)` (docs/model.md) or any
other law's `phi'(0, k)`. It works in a Chebyshev basis on the fitting interval (well
conditioned) and reports the coefficients in Eq. 44's monomial form, constant term first.

Precision: fitting needs float64. These functions do not change JAX's configuration; they raise
`RuntimeError` unless float64 is enabled (`jax.config.update("jax_enable_x64", True)` in the
calling script), and they cast every input to float64.
"""

from __future__ import annotations

import dataclasses
import functools
import math
import time
from collections.abc import Callable, Sequence
from typing import Any

import jax
import jax.numpy as jnp
import numpy as np
import optax

from jaxbc._src.domain import check_arrays
from jaxbc._src.kinematics import Kinematics
from jaxbc._src.methods.coefficient import effective_specularity
from jaxbc._src.methods.correlations import EQ44_COEFFICIENTS, phi0_eq44, phi_prime_fit

__all__ = [
    "MINIMAX_SCHEDULE",
    "Eq44Fit",
    "FitResult",
    "eq44_error_table",
    "fit",
    "max_relative_error",
    "refit_eq44",
    "require_float64",
    "target_phi_prime",
]

MINIMAX_SCHEDULE: tuple[tuple[float, int], ...] = (
    (2.0, 300),
    (8.0, 300),
    (32.0, 300),
    (128.0, 300),
)
"""`(p, steps)` stages of :func:`refit_eq44`'s minimax loss: least squares, then growing `p`
towards the max norm.

Value: `((2.0, 300), (8.0, 300), (32.0, 300), (128.0, 300))`."""


def require_float64() -> None:
    """Raise `RuntimeError` unless JAX float64 is enabled (fits are done in float64).

    Only reads `jax_enable_x64`; never changes JAX's configuration.

    Raises
    ------
    RuntimeError
        If `jax.config.read("jax_enable_x64")` is false.
    """
    if not jax.config.read("jax_enable_x64"):
        raise RuntimeError(
            "jaxbc.fit works in float64: call jax.config.update('jax_enable_x64', True) "
            "at the start of your script (the library never changes JAX's configuration)."
        )


def _f64(x):
    return jnp.asarray(x, jnp.float64)


def target_phi_prime(r, k, *, law="rigid", kinematics=None, method="auto", **options):
    """`phi'(r, k)` by :func:`jaxbc.effective_specularity`, in float64, as fit targets.

    Parameters
    ----------
    r, k : array_like
        Sample points (broadcast); cast to float64.
    law, kinematics, method, **options
        As for :func:`jaxbc.effective_specularity` (e.g. `law="wu", method="quadrature"`;
        `options`: `nodes` or `phi0`). `law` must be a name: `k` is always passed, and
        a law instance carries its own.

    Returns
    -------
    jax.Array
        float64 `phi'` at the points, in their broadcast shape.

    Raises
    ------
    RuntimeError
        If float64 is not enabled (:func:`require_float64`).
    ValueError
        Naming the argument, if `r` or `k` is not real (complex included) or `None`, or if
        they do not broadcast; or as for :func:`jaxbc.effective_specularity`
        (concrete `k` outside the method's range, a law instance with `k`, an unknown or
        unsupported law, kinematics or method, an option the method does not take).
    """
    require_float64()
    check_arrays(r=r, k=k)
    r, k = jnp.broadcast_arrays(_f64(r), _f64(k))
    return effective_specularity(r, k, law=law, kinematics=kinematics, method=method, **options)


@dataclasses.dataclass(frozen=True)
class FitResult:
    """Outcome of :func:`fit`.

    A frozen dataclass (not a pytree), built by :func:`fit`; its fields are its constructor's
    parameters.

    Parameters
    ----------
    params : pytree
        Fitted parameters (float64 arrays, same structure as the initial ones).
    loss_history : numpy.ndarray
        Loss after every optimiser step, all stages concatenated.
    stage_ends : tuple of int
        Index in `loss_history` where each `(p, steps)` stage ends.
    max_rel_error : float
        `max |model/target - 1|` over the sample points (`max |model - target|` for
        `loss="absolute"`).
    seconds : float
        Wall time of the fit, compilation included.

    Raises
    ------
    TypeError
        From the dataclass constructor, for a missing or unexpected field; the values are not
        checked. Assigning to a field raises `dataclasses.FrozenInstanceError`.
    """

    params: Any
    loss_history: np.ndarray
    stage_ends: tuple[int, ...]
    max_rel_error: float
    seconds: float


def _errors(model, params, r, k, target, weights, kind):
    pred = model(r, k, params)
    if kind == "relative":
        e = pred / target - 1.0
    else:
        e = pred - target
    return e * weights


def _lp_loss(e, p):
    """`max|e| (mean (|e|/max|e|)^p)^(1/p)` (`p` may be traced), the `L_p` mean of the
    errors, scaled by `max |e|` so that large `p` neither under- nor overflows."""
    a = jnp.abs(e)
    m = jax.lax.stop_gradient(jnp.max(a)) + 1e-300
    return m * jnp.mean((a / m) ** p) ** (1.0 / p)


def _value_and_grad(loss_fn, params, state):
    """The loss and its gradient at `params`: read from the optimiser's state where a line
    search left them there (`optax.lbfgs`), computed otherwise."""
    try:
        return optax.value_and_grad_from_state(loss_fn)(params, state=state)
    except (KeyError, ValueError):  # no value in this optimiser's state (at trace time)
        return jax.value_and_grad(loss_fn)(params)


@functools.lru_cache(maxsize=64)
def _compiled_run(model, loss, optimizer, steps):
    """One jitted `lax.scan` of `steps` optimiser steps (cached: one compilation per
    model, settings and data shapes; `p` is an argument)."""
    extra = isinstance(optimizer, optax.GradientTransformationExtraArgs)

    def run(params, r, k, target, w, p):
        def loss_fn(q):
            return _lp_loss(_errors(model, q, r, k, target, w, loss), p)

        def step(carry, _):
            q, state = carry
            value, grad = _value_and_grad(loss_fn, q, state)
            if extra:  # a line search evaluates the loss itself
                updates, state = optimizer.update(
                    grad, state, q, value=value, grad=grad, value_fn=loss_fn
                )
            else:
                updates, state = optimizer.update(grad, state, q)
            return (optax.apply_updates(q, updates), state), value

        init = (params, optimizer.init(params))
        (q, _), values = jax.lax.scan(step, init, None, length=steps)
        return q, values

    return jax.jit(run)


def fit(
    model: Callable,
    params: Any,
    r,
    k,
    target=None,
    *,
    law="rigid",
    kinematics: Kinematics | None = None,
    method: str = "auto",
    loss: str = "relative",
    schedule: Sequence[tuple[float, int]] = MINIMAX_SCHEDULE,
    optimizer: optax.GradientTransformation | None = None,
    weights=None,
    seed: int = 0,
    init_noise: float = 0.0,
    progress: Callable[[str], None] | None = None,
) -> FitResult:
    r"""Fit `model(r, k, params)` to `phi'` by gradient descent (optax), float64.

    Minimises `|| w (model/target - 1) ||_p` (`loss="relative"`) or `|| w (model -
    target) ||_p` (`"absolute"`) over the sample points, for each `(p, steps)` of
    `schedule` in turn, continuing from the previous stage. Growing `p` approaches the
    minimax (max-error) fit.

    Parameters
    ----------
    model : callable
        `model(r, k, params) -> phi'`, jit- and grad-able in `params`.
    params : pytree
        Initial parameters (cast to float64).
    r, k : array_like
        Sample points, broadcast together (cast to float64).
    target : array_like, optional
        `phi'` at the points. Default: :func:`target_phi_prime` with `law`, `kinematics`
        and `method` (e.g. `law="wu", method="quadrature"`); any law, method of the library.
    loss : {"relative", "absolute"}
        Error measured.
    schedule : sequence of (p, steps)
        Norm exponent and number of optimiser steps per stage (default
        :data:`MINIMAX_SCHEDULE`).
    optimizer : optax.GradientTransformation, optional
        Any optax optimiser (default `optax.lbfgs()`: zoom line search, deterministic, no
        learning rate; e.g. `optax.adam(1e-3)`). One that takes the loss as extra
        arguments (`value`, `grad`, `value_fn`: a line search) is given them.
    weights : array_like, optional
        Per-point weights on the error (broadcast with the points).
    seed : int
        Seed of `jax.random` for the initial perturbation (used when `init_noise > 0`).
    init_noise : float
        Relative size of a random perturbation of the initial parameters (default 0: none).
    progress : callable, optional
        Called with one line of text at the end of each stage.
    law, kinematics, method
        Reference `phi'` when `target` is omitted, as for :func:`target_phi_prime`.

    Returns
    -------
    FitResult
        Fitted parameters, loss history, stage ends, the final max error (unweighted) and the
        wall time. A stage whose result is not finite is discarded (the previous parameters
        are kept; its losses stay in the history).

    Raises
    ------
    RuntimeError
        If float64 is not enabled.
    ValueError
        For an unknown `loss`, an `optimizer` that is not an optax
        `GradientTransformation`, or non-positive targets with
        `loss="relative"`; for `r`, `k`, `target` or `weights` that are not real
        (complex included; `None` for `r`, `k`) or do not broadcast (naming them); as
        for :func:`target_phi_prime` when `target` is omitted.
    """
    require_float64()
    if loss not in ("relative", "absolute"):
        raise ValueError(f"loss must be 'relative' or 'absolute'; got {loss!r}.")
    if optimizer is None:
        optimizer = optax.lbfgs()
    if not isinstance(optimizer, optax.GradientTransformation):
        raise ValueError(
            "optimizer must be an optax.GradientTransformation, e.g. optax.lbfgs() or "
            f"optax.adam(1e-3); got {optimizer!r}."
        )
    check_arrays(r=r, k=k, target=target, weights=weights, optional=("target", "weights"))
    t0 = time.perf_counter()
    r, k = jnp.broadcast_arrays(_f64(r), _f64(k))
    if target is None:
        target = target_phi_prime(r, k, law=law, kinematics=kinematics, method=method)
    target = jnp.broadcast_to(_f64(target), r.shape)
    if loss == "relative" and not bool(jnp.all(target > 0)):
        raise ValueError("target must be > 0 everywhere for loss='relative' (drop k = 0 points).")
    w = jnp.ones_like(r) if weights is None else jnp.broadcast_to(_f64(weights), r.shape)
    params = jax.tree_util.tree_map(_f64, params)
    if init_noise > 0:
        leaves, tree = jax.tree_util.tree_flatten(params)
        keys = jax.random.split(jax.random.PRNGKey(seed), len(leaves))
        leaves = [
            x * (1.0 + init_noise * jax.random.normal(kk, x.shape, jnp.float64))
            for x, kk in zip(leaves, keys, strict=True)
        ]
        params = jax.tree_util.tree_unflatten(tree, leaves)

    history = []
    ends = []
    for p, steps in schedule:
        run = _compiled_run(model, loss, optimizer, int(steps))
        new, values = run(params, r, k, target, w, jnp.float64(p))
        values = np.asarray(values)
        # keep the stage's result only if it is finite (a line search can fail at huge p)
        if all(bool(jnp.all(jnp.isfinite(x))) for x in jax.tree_util.tree_leaves(new)):
            params = new
        history.append(values)
        ends.append(sum(len(h) for h in history))
        if progress is not None:
            err = float(jnp.max(jnp.abs(_errors(model, params, r, k, target, w, loss))))
            progress(
                f"  stage p={p:g}: {int(steps)} steps, loss {values[-1]:.3e}, max error {err:.3e}"
            )

    err = float(jnp.max(jnp.abs(_errors(model, params, r, k, target, 1.0, loss))))
    return FitResult(
        params=params,
        loss_history=np.concatenate(history) if history else np.zeros(0),
        stage_ends=tuple(ends),
        max_rel_error=err,
        seconds=time.perf_counter() - t0,
    )


def max_relative_error(approx, exact) -> float:
    """`max |approx/exact - 1|` (NaN-free inputs expected).

    Plain NumPy in float64; does not need JAX float64.

    Parameters
    ----------
    approx, exact : array_like
        Approximate and reference values, broadcast together (cast to float64).

    Returns
    -------
    float
        The largest relative error: `inf` where `exact = 0` and `approx != 0` (with a
        NumPy `RuntimeWarning`), NaN if any input is NaN.

    Raises
    ------
    ValueError
        Naming the argument, for inputs that are not real numbers (complex included) or
        `None`, or that do not broadcast; from NumPy, for empty inputs.
    """
    check_arrays(approx=approx, exact=exact)
    approx = np.asarray(approx, np.float64)
    exact = np.asarray(exact, np.float64)
    return float(np.max(np.abs(approx / exact - 1.0)))


# --------------------------------------------------------------------------------------------
# Eq. 44 refit


def _cheb_to_monomial(cheb, lo, hi) -> tuple[float, ...]:
    poly = np.polynomial.Chebyshev(np.asarray(cheb, np.float64), domain=[lo, hi]).convert(
        kind=np.polynomial.Polynomial
    )
    return tuple(float(c) for c in poly.coef)


def _monomial_to_cheb(coeffs, lo, hi) -> np.ndarray:
    poly = np.polynomial.Polynomial(np.asarray(coeffs, np.float64))
    return poly.convert(kind=np.polynomial.Chebyshev, domain=[lo, hi]).coef


@dataclasses.dataclass(frozen=True)
class Eq44Fit:
    """Outcome of :func:`refit_eq44`.

    A frozen dataclass (not a pytree), built by :func:`refit_eq44`; its fields are its
    constructor's parameters.

    Parameters
    ----------
    coefficients : tuple of float
        Refitted Eq. 44 coefficients, monomial form, constant term first (the order of
        :data:`jaxbc.EQ44_COEFFICIENTS`).
    loss_history : numpy.ndarray
        Loss per optimiser step.
    stage_ends : tuple of int
        Stage boundaries in `loss_history`.
    k_range : tuple of float
        Fitting interval `(k_min, k_max)`.
    law : str
        Law whose `phi'(0, k)` was fitted.
    errors : dict
        :func:`eq44_error_table` rows for `"paper"` and `"refit"`.
    seconds : float
        Wall time.

    Raises
    ------
    TypeError
        From the dataclass constructor, for a missing or unexpected field; the values are not
        checked. Assigning to a field raises `dataclasses.FrozenInstanceError`.
    """

    coefficients: tuple[float, ...]
    loss_history: np.ndarray
    stage_ends: tuple[int, ...]
    k_range: tuple[float, float]
    law: str
    errors: dict
    seconds: float


def _phi0_target(k, law, kinematics, method):
    if law == "rigid" and kinematics in (None, "planar") and method in ("auto", "exact"):
        return 2.0 * jnp.arctan(k) / (7.0 * math.pi)  # docs/model.md, exact
    return target_phi_prime(jnp.zeros_like(k), k, law=law, kinematics=kinematics, method=method)


def eq44_error_table(
    coefficients=EQ44_COEFFICIENTS,
    *,
    law="rigid",
    kinematics: Kinematics | None = None,
    method: str = "auto",
    k_min: float = 0.2,
    k_max: float = 10.0,
    n_k: int = 400,
    n_r: int = 200,
    phi0_k=None,
    phi0_target=None,
) -> dict:
    """Measured errors of an Eq. 44 coefficient set (and of Eq. 43 fed by it).

    Parameters
    ----------
    coefficients : sequence of float
        Monomial coefficients, constant first (seven for Eq. 44; any length is evaluated).
    law, kinematics, method
        Reference `phi'` (default: exact rigid, planar), as for :func:`target_phi_prime`
        (`law` a name). For the rigid law, planar, with `"auto"` or `"exact"`, the
        `phi'_0` target is the closed form `2 atan(k) / (7 pi)`.
    k_min, k_max : float
        Interval where Eq. 44 is used (MFiX uses `2k/(7 pi)` for `k <= 0.2`),
        `0 < k_max`; `k_min <= k_max` is assumed, not checked.
    n_k : int
        Number of `k` points (geometric on `[1e-4, k_max]`) for `phi'_0`; the Eq. 43
        grid uses `max(n_k // 8, 20)` of them on `[max(k_min, 0.05), k_max]`.
    n_r : int
        Number of nonzero `r` points (geometric on `[1e-3, 1e3]`, plus `r = 0`) of the
        Eq. 43 grid.
    phi0_k : array_like, optional
        `k` points for the `phi'_0` comparison instead of the default grid.
    phi0_target : array_like, optional
        `phi'(0, k)` at those points instead of the computed reference (broadcast with
        them).

    Returns
    -------
    dict
        `phi0_max_rel` (Eq. 44 on `[k_min, k_max]`), `phi0_argmax_k`, `phi0_max_abs`
        (on `(0, k_max]`, polynomial alone), `phi0_mfix_max_rel` (with MFiX's linear branch
        below 0.2, on `(0, k_max]`), `eq43_max_rel` (Eq. 43 fed by it, over
        `r in [0, inf)`, `k in [max(k_min, 0.05), k_max]`) and its location.

    Raises
    ------
    RuntimeError
        If float64 is not enabled.
    ValueError
        As for :func:`target_phi_prime` (e.g. `method="series"` on `k >= 1`,
        `method="fit"` beyond `k = 10`, an unknown or unsupported law or method), or from
        `numpy.geomspace` for `k_max = 0`.
    """
    require_float64()
    kk = jnp.asarray(np.geomspace(1e-4, k_max, n_k) if phi0_k is None else phi0_k, jnp.float64)
    t = _phi0_target(kk, law, kinematics, method) if phi0_target is None else _f64(phi0_target)
    poly = phi0_eq44(kk, coefficients, small_k_linear=False)
    mfix = phi0_eq44(kk, coefficients, small_k_linear=True)
    inside = np.asarray(kk >= k_min)
    rel = np.abs(np.asarray(poly / t - 1.0))
    i = int(np.argmax(np.where(inside, rel, -1.0)))
    out = {
        "phi0_max_rel": float(rel[i]),
        "phi0_argmax_k": float(kk[i]),
        "phi0_max_abs": float(np.max(np.abs(np.asarray(poly - t)))),
        "phi0_mfix_max_rel": float(np.max(np.abs(np.asarray(mfix / t - 1.0)))),
    }
    # Eq. 43 fed by this phi'_0, against the reference phi'(r, k)
    k2 = np.geomspace(max(k_min, 0.05), k_max, max(n_k // 8, 20))
    r2 = np.concatenate([[0.0], np.geomspace(1e-3, 1e3, n_r)])
    K, R = (jnp.asarray(a, jnp.float64) for a in np.meshgrid(k2, r2, indexing="ij"))
    ref = target_phi_prime(R, K, law=law, kinematics=kinematics, method=method)
    approx = phi_prime_fit(R, K, phi0_eq44(K, coefficients, small_k_linear=True))
    e = np.abs(np.asarray(approx / ref - 1.0))
    j = np.unravel_index(int(np.argmax(e)), e.shape)
    out["eq43_max_rel"] = float(e[j])
    out["eq43_argmax_r"] = float(R[j])
    out["eq43_argmax_k"] = float(K[j])
    return out


def refit_eq44(
    *,
    law="rigid",
    kinematics: Kinematics | None = None,
    method: str = "auto",
    k_min: float = 0.2,
    k_max: float = 10.0,
    n_k: int = 400,
    loss: str = "relative",
    schedule: Sequence[tuple[float, int]] = MINIMAX_SCHEDULE,
    seed: int = 0,
    init=EQ44_COEFFICIENTS,
    progress: Callable[[str], None] | None = None,
) -> Eq44Fit:
    r"""Refit the seven coefficients of Eq. 44 by gradient descent (optax), float64.

    Fits `phi'_0(k) = sum_j c_j k^j` (`j = 0..6`) to `phi'(0, k)` of the given law on
    `k_min <= k <= k_max`; for the default (exact rigid, planar) the target is
    `2 atan(k) / (7 pi)` (docs/model.md). Internally the polynomial is written in the Chebyshev
    basis of `[k_min, k_max]` (well conditioned); the result is converted back to the
    monomial form of Eq. 44. The default `k_min = 0.2` is where MFiX switches to
    `2k/(7 pi)`; `loss="relative"` minimises the relative error there.

    Parameters
    ----------
    law, kinematics, method
        Reference `phi'(0, k)` (e.g. `law="wu", method="quadrature"`).
    k_min, k_max : float
        Fitting interval, `0 <= k_min < k_max`.
    n_k : int
        Number of sample points (geometric spacing).
    loss, schedule, seed
        As for :func:`fit`.
    init : sequence of 7 floats
        Starting coefficients (default: the paper's).

    Returns
    -------
    Eq44Fit
        Coefficients, loss history and the side-by-side error table (paper vs refit).

    Raises
    ------
    ValueError
        For `k_min < 0` or `k_max <= k_min`; as for :func:`fit` (e.g. a `phi'(0, k)`
        target that is not positive with `loss="relative"`) and
        :func:`eq44_error_table` (a law, kinematics or method :func:`target_phi_prime`
        refuses).
    RuntimeError
        If float64 is not enabled.
    """
    require_float64()
    if not (0.0 <= k_min < k_max):
        raise ValueError(f"need 0 <= k_min < k_max; got k_min={k_min!r}, k_max={k_max!r}.")
    t0 = time.perf_counter()
    lo = max(k_min, 1e-4)
    kk = jnp.asarray(np.geomspace(lo, k_max, n_k), jnp.float64)
    target = _phi0_target(kk, law, kinematics, method)
    cheb0 = jnp.asarray(_monomial_to_cheb(init, k_min, k_max))
    scale = 2.0 / (k_max - k_min)

    def model(r, k, c):
        u = (k - k_min) * scale - 1.0
        return _chebval(u, c)

    res = fit(
        model,
        cheb0,
        jnp.zeros_like(kk),
        kk,
        target,
        loss=loss,
        schedule=schedule,
        seed=seed,
        progress=progress,
    )
    coeffs = _cheb_to_monomial(np.asarray(res.params), k_min, k_max)
    errs = {
        "paper": eq44_error_table(
            EQ44_COEFFICIENTS,
            law=law,
            kinematics=kinematics,
            method=method,
            k_min=k_min,
            k_max=k_max,
        ),
        "refit": eq44_error_table(
            coeffs, law=law, kinematics=kinematics, method=method, k_min=k_min, k_max=k_max
        ),
    }
    return Eq44Fit(
        coefficients=coeffs,
        loss_history=res.loss_history,
        stage_ends=res.stage_ends,
        k_range=(float(k_min), float(k_max)),
        law=law if isinstance(law, str) else type(law).__name__,
        errors=errs,
        seconds=time.perf_counter() - t0,
    )


def _chebval(u, c):
    """Clenshaw evaluation of `sum_j c_j T_j(u)`."""
    b1 = jnp.zeros_like(u)
    b2 = jnp.zeros_like(u)
    for cj in c[:0:-1]:
        b1, b2 = 2.0 * u * b1 - b2 + cj, b1
    return u * b1 - b2 + c[0]
