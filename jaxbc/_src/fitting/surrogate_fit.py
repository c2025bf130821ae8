"""Fitting the surrogate's coefficients (:mod:`jaxbc._src.methods.surrogate`) to a reference
method, and measuring them: what `scripts/make_surrogates.py` runs to make the shipped
`jaxbc/data/surrogate_<law>.json`.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable

import jax.numpy as jnp
import numpy as np

from jaxbc._src.fitting.fit import fit, require_float64, target_phi_prime
from jaxbc._src.kinematics import Kinematics
from jaxbc._src.methods.surrogate import surrogate_phi_prime

__all__ = [
    "FIT_CHAINS",
    "fit_surrogate",
    "fit_surrogate_shipped",
    "surrogate_errors",
    "surrogate_record",
    "surrogate_sample_points",
]

#: Numerator degree `M` of `G` in `t` and polynomial degree of its coefficients in `x`.
M_DEFAULT = 5
DQ_DEFAULT = 4
DA_DEFAULT = 6


def surrogate_sample_points(
    k_min: float = 0.01,
    k_max: float = 10.0,
    n_k: int = 80,
    n_s: int = 140,
    law: str = "rigid",
) -> tuple[np.ndarray, np.ndarray]:
    """Fitting/measuring points: `k` geometric, `r = s r_c(k)` with `s` in
    `{0} U [1e-3, 1e4]` geometric (`r_c` of the rigid law), as float64 numpy arrays.

    `r_c(k) = k sqrt(pi/6) / atan(k)` is the slip where the two limits of the rigid-body
    `phi'` cross (module docstring).

    Parameters
    ----------
    k_min, k_max : float
        Interval of `k`, both `> 0` (geometric spacing).
    n_k : int
        Number of `k` values, `>= 0`.
    n_s : int
        Number of nonzero `s` values, `>= 0` (`s = 0` is always included).
    law : str
        Unused: the points are those of the rigid law whatever `law` is.

    Returns
    -------
    r, k : numpy.ndarray
        Flat float64 arrays of `n_k * (n_s + 1)` points, ordered by `k` then `s`.

    Raises
    ------
    ValueError
        From `numpy.geomspace` for `k_min` or `k_max` equal to 0, or for negative
        `n_k` or `n_s`. (Negative `k_min` is not refused here: the end points are
        `k_min` and `k_max`, those between NaN, with a NumPy `RuntimeWarning`.)
    """
    ks = np.geomspace(k_min, k_max, n_k)
    ss = np.concatenate([[0.0], np.geomspace(1e-3, 1e4, n_s)])
    K, S = np.meshgrid(ks, ss, indexing="ij")
    rc = K * math.sqrt(math.pi / 6.0) / np.arctan(K)
    return (S * rc).ravel(), K.ravel()


def _initial_params(m, dq, da):
    """Start: `P` a truncated Taylor series of `atan(x)/x`; `G` a fixed rational fitted
    (once, by least squares, in this parametrisation) to the exact `phi'` at `k = 0.01`."""
    A = np.zeros(da)
    for j in range(min(da, 3)):
        A[j] = (-1.0) ** (j + 1) / (2 * j + 3)
    C = np.zeros((2 * m - 1, dq + 1))
    base = {
        3: [1.438, 0.358, 0.141, 1.196, 0.292],
        5: [1.406, 0.351, 0.88, -0.047, 0.331, 0.869, 0.638, 0.723, -0.048],
    }.get(m, [0.5] * (2 * m - 1))
    C[:, 0] = base
    return {"A": jnp.asarray(A), "C": jnp.asarray(C)}


def fit_surrogate(
    law="rigid",
    *,
    kinematics: Kinematics | None = None,
    method: str = "auto",
    m: int = M_DEFAULT,
    dq: int = DQ_DEFAULT,
    da: int = DA_DEFAULT,
    k_min: float = 0.01,
    k_max: float = 10.0,
    continuation=(0.5, 2.0, 5.0),
    steps: int = 400,
    n_k: int = 60,
    n_s: int = 110,
    init=None,
    final_schedule=None,
    progress: Callable[[str], None] | None = None,
) -> dict:
    """Fit the surrogate's coefficients with :func:`jaxbc.fit.fit` (float64 required).

    Stages: (1) `P` alone against `phi'(0, k)`; (2) everything, least squares, widening the
    `k` interval through `continuation` up to `k_max`; (3) minimax refinement (growing
    `p`). Deterministic: fixed starting point, L-BFGS.

    Parameters
    ----------
    law, kinematics, method
        Reference `phi'` (e.g. `law="wu", method="quadrature"`).
    m, dq, da : int
        Degrees (see :func:`surrogate_phi_prime`).
    k_min, k_max : float
        Fitting interval of `k`.
    continuation : sequence of float
        Intermediate upper ends of the `k` interval.
    steps : int
        L-BFGS steps per stage.
    n_k, n_s : int
        Sample grid (see :func:`surrogate_sample_points`).
    init : dict, optional
        Starting parameters (default: a fixed guess).
    final_schedule : sequence of (p, steps), optional
        Schedule of the last stage (default `((2, steps), (8, steps), (32, steps))`); e.g.
        `((32, 1000), (128, 1000))` to continue a minimax fit from `init`.
    progress : callable, optional
        Receives one line per stage.

    Returns
    -------
    dict
        `{"params", "loss_history", "seconds", "law", ...}`; JSON-ready via
        :func:`surrogate_record`.

    Raises
    ------
    RuntimeError
        If float64 is not enabled (:func:`jaxbc.fit.require_float64`).
    ValueError
        From :func:`jaxbc.fit.target_phi_prime` (as for :func:`jaxbc.effective_specularity`):
        an unknown law, kinematics or method, a method that does not support them, or `k`
        outside the method's range. The first stage samples `k` up to `max(k_max, 100)`,
        so methods limited to `k <= 10` (`"fit"`, `"series"`, the Wu surrogate) are
        refused. `law` must be a name: a law instance conflicts with the `k` of the sample
        points. Also for `k_min <= 0` (from `numpy.geomspace` at 0; from the check
        `k >= 0` of :func:`jaxbc.effective_specularity` below 0).
    """
    require_float64()
    t0 = time.perf_counter()
    say = progress or (lambda s: None)
    params = _initial_params(m, dq, da) if init is None else init
    history = []
    opts = dict(law=law, kinematics=kinematics, method=method)

    # (1) phi'(0, k) alone
    kk = np.geomspace(k_min, max(k_max, 100.0), 200)
    t_phi0 = target_phi_prime(np.zeros_like(kk), kk, **opts)

    def model0(r, k, A):
        return surrogate_phi_prime(r, k, {"A": A, "C": params["C"]})

    say(f"surrogate[{law}]: phi'(0,k) polynomial")
    res = fit(model0, params["A"], np.zeros_like(kk), kk, t_phi0, schedule=((2.0, steps),))
    params = {"A": res.params, "C": params["C"]}
    history.append(res.loss_history)

    # (2) continuation in k_max, least squares; (3) minimax on the full interval
    uppers = [u for u in continuation if u < k_max] + [k_max]
    for i, upper in enumerate(uppers):
        r, k = surrogate_sample_points(k_min, upper, n_k, n_s)
        target = target_phi_prime(r, k, **opts)
        last = i == len(uppers) - 1
        final = final_schedule or ((2.0, steps), (8.0, steps), (32.0, steps))
        schedule = tuple(final) if last else ((2.0, steps),)
        say(f"surrogate[{law}]: k in [{k_min:g}, {upper:g}], {len(r)} points")
        res = fit(
            surrogate_phi_prime,
            params,
            r,
            k,
            target,
            schedule=schedule,
            progress=progress,
        )
        params = res.params
        history.append(res.loss_history)
    return {
        "law": law if isinstance(law, str) else type(law).__name__,
        "kinematics": "planar" if kinematics is None else kinematics,
        "method": method,
        "params": {"A": np.asarray(params["A"]), "C": np.asarray(params["C"])},
        "loss_history": np.concatenate(history),
        "fit_max_rel_error": res.max_rel_error,
        "k_fit_range": (k_min, k_max),
        "seconds": time.perf_counter() - t0,
    }


FIT_CHAINS: dict[str, tuple] = {
    "wu": (
        (6, 8, 400, None),  # from the fixed start, with continuation in k_max
        (6, 8, 1000, None),
        (6, 8, 1500, None),
        (8, 10, 800, ((8.0, 800), (32.0, 800), (128.0, 800))),
        (10, 12, 1000, ((16.0, 1000), (64.0, 1000), (256.0, 1000))),
        (10, 12, 1000, ((64.0, 1000), (256.0, 1000), (1024.0, 1000))),
    )
}
"""Laws whose shipped coefficients come from a chain of warm-started fits (one fit from the
fixed start does not reach 1e-3 for Wu et al.): stages `(dq, da, steps, final_schedule)`,
the polynomial degrees in `x` zero-padded from the previous stage."""


def _pad(params, dq, da):
    C = np.asarray(params["C"])
    A = np.asarray(params["A"])
    C = np.pad(C, ((0, 0), (0, dq + 1 - C.shape[1])))
    A = np.pad(A, (0, da - A.shape[0]))
    return {"A": jnp.asarray(A), "C": jnp.asarray(C)}


def fit_surrogate_shipped(
    law: str = "rigid",
    *,
    method: str = "auto",
    progress: Callable[[str], None] | None = None,
) -> dict:
    """Fit the surrogate as shipped for `law`: :func:`fit_surrogate` with its defaults, or the
    chain of warm-started fits in :data:`FIT_CHAINS` (deterministic; Wu et al.: a few minutes).

    Parameters
    ----------
    law : str
        Law name; a chain is used where :data:`FIT_CHAINS` has one (`"wu"`), otherwise one
        :func:`fit_surrogate` call with its defaults.
    method : str
        Reference method for `phi'`, as for :func:`fit_surrogate`.
    progress : callable, optional
        Receives one line per chain stage and per fitting stage.

    Returns
    -------
    dict
        As :func:`fit_surrogate`; `seconds` sums the chain.

    Raises
    ------
    RuntimeError
        If float64 is not enabled.
    ValueError
        As for :func:`fit_surrogate`.
    """
    chain = FIT_CHAINS.get(law) if isinstance(law, str) else None
    if not chain:
        return fit_surrogate(law, method=method, progress=progress)
    res, seconds = None, 0.0
    for i, (dq, da, steps, final) in enumerate(chain):
        if progress:
            progress(
                f"surrogate[{law}] chain {i + 1}/{len(chain)}: dq={dq}, da={da}, {steps} steps"
            )
        kw = dict(dq=dq, da=da, steps=steps, final_schedule=final, progress=progress)
        if res is not None:
            kw.update(init=_pad(res["params"], dq, da), continuation=())
        res = fit_surrogate(law, method=method, **kw)
        seconds += res["seconds"]
    res["seconds"] = seconds
    return res


def surrogate_errors(
    params,
    *,
    law="rigid",
    kinematics: Kinematics | None = None,
    method: str = "auto",
    k_ranges=((0.01, 10.0), (0.01, 100.0)),
    n_k: int = 120,
    n_s: int = 200,
) -> dict:
    """Max relative error of the surrogate against `phi'` on dense grids (float64).

    Returns `{"k<=K": {"max_rel": e, "r": r, "k": k}}` for each `(k_lo, K)` in
    `k_ranges`; `r` covers `{0} U [1e-3 r_c, 1e4 r_c]` (and beyond, the asymptote holds).

    Parameters
    ----------
    params : dict
        Surrogate coefficients `{"A", "C"}` (see :func:`surrogate_phi_prime`).
    law, kinematics, method
        Reference `phi'`, as for :func:`jaxbc.fit.target_phi_prime` (`law` a name).
    k_ranges : sequence of (float, float)
        `(k_lo, K)` intervals, `0 < k_lo <= K`, each measured separately.
    n_k, n_s : int
        Grid size per interval, as for :func:`surrogate_sample_points`; the `r` of that grid
        is scaled by 1.0137 to stay off the fitting points.

    Returns
    -------
    dict
        One entry `"k<=K"` per interval (`K` formatted with `%g`): `max_rel`, the
        largest `|surrogate/reference - 1|`, and the `r` and `k` where it occurs (Python
        floats).

    Raises
    ------
    RuntimeError
        If float64 is not enabled.
    ValueError
        From :func:`jaxbc.fit.target_phi_prime` (unknown or unsupported law, kinematics or
        method; `k` outside the method's range, including `k_lo < 0`), or from
        `numpy.geomspace` for `k_lo = 0`.
    KeyError
        If `params` lacks `"A"` or `"C"`.
    """
    require_float64()
    out = {}
    for lo, hi in k_ranges:
        r, k = surrogate_sample_points(lo, hi, n_k, n_s)
        # offset the grid from the fitting nodes
        r = r * 1.0137
        ref = np.asarray(target_phi_prime(r, k, law=law, kinematics=kinematics, method=method))
        approx = np.asarray(surrogate_phi_prime(jnp.asarray(r), jnp.asarray(k), params))
        e = np.abs(approx / np.where(ref > 0, ref, 1.0) - 1.0)
        i = int(np.argmax(e))
        out[f"k<={hi:g}"] = {"max_rel": float(e[i]), "r": float(r[i]), "k": float(k[i])}
    return out


def surrogate_record(result: dict, errors: dict) -> dict:
    """JSON-ready dict of a fitted surrogate (coefficients, degrees, measured errors).

    The form of `jaxbc/data/surrogate_<law>.json` and of `python -m jaxbc refit`'s output.

    Parameters
    ----------
    result : dict
        What :func:`fit_surrogate` or :func:`fit_surrogate_shipped` returns (`params`,
        `law`, `kinematics`, `method`, `k_fit_range`, `seconds`).
    errors : dict
        What :func:`surrogate_errors` returns for these parameters.

    Returns
    -------
    dict
        Plain floats and lists: `form`, `law`, `kinematics`, `reference_method`, `A`,
        `C`, `k_fit_range`, `max_rel_error`, `fit_seconds`.

    Raises
    ------
    KeyError
        If `result` lacks one of the keys above.
    """
    p = result["params"]
    return {
        "form": "jaxbc.surrogate v1: phi' = phi0(k) G(zeta,x) / sqrt(1+t) (see jaxbc/surrogate.py)",
        "law": result["law"],
        "kinematics": result["kinematics"],
        "reference_method": result["method"],
        "A": [float(v) for v in np.asarray(p["A"])],
        "C": [[float(v) for v in row] for row in np.asarray(p["C"])],
        "k_fit_range": list(result["k_fit_range"]),
        "max_rel_error": errors,
        "fit_seconds": round(float(result["seconds"]), 2),
    }
