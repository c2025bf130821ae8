r"""A smooth surrogate working expression for `phi'(r, k)` (`method="surrogate"`).

Eq. 43 jumps in curvature where its two branches meet and starts linearly in `r` (the exact
`phi'` is even and analytic in `r`). The surrogate keeps the two exact limits of
docs/model.md and fits a smooth correction between them:

* `phi'(0, k) = 2 atan(k) / (7 pi)`, with `atan(k) = 2 x P(x^2)`, `x = k / (1 + sqrt(1 +
  k^2))` (the half-angle argument, `0 <= x < 1`) and `P` a fitted polynomial (for the rigid
  law `P` approximates `atan(x)/x`; for other laws it absorbs their `phi'(0, k)`);
* `phi' -> 2k / (7 sqrt(6 pi) r)` as `r -> inf` (all sliding), built in exactly.

With `phi'_0` the first, `r_c = 2k / (7 sqrt(6 pi) phi'_0)` the slip where the two limits
cross (the branch point of Eq. 43, halved) and `t = (r / r_c)^2`,

.. math::

    \phi' = \phi'_0(k)\, \frac{G(t, x)}{\sqrt{1 + t}}, \qquad
    G = \frac{1 + a_1 t + \dots + a_M t^M}{1 + b_1 t + \dots + b_{M-1} t^{M-1} + a_M t^M},

whose coefficients are polynomials in `x` (the shipped sets keep numerator and denominator
above 0.5 for `0 <= x <= 1`, `t >= 0`: no pole; tests check it). `G(0) = 1` and `G -> 1`
as `t -> inf` give both limits exactly; `G` is a function of `r^2`, so `phi'` is even and
smooth (C-infinity) in `r` and `k`. The cost is a few dozen multiply-adds, two square roots,
one reciprocal square root and two divisions (no transcendental functions).

Coefficients are fitted with :func:`jaxbc.fit.fit` (`scripts/make_surrogates.py`,
:func:`jaxbc.surrogate.fit_surrogate`) and shipped in `jaxbc/data/surrogate_<law>.json` with
their measured errors: rigid body (against the exact `phi'`; 5.3e-4 for `0.01 <= k <= 10`,
2.9e-3 up to `k = 100`) and Wu et al. (against `method="quadrature"`; 9.9e-4 for
`0.01 <= k <= 10`, 1.02e-3 as `k -> 0`; fitted there only, about 10% at `k = 100`, where
Wu's `phi'` falls towards 0.094).
"""

from __future__ import annotations

import functools
import json
import math
from collections.abc import Callable
from importlib import resources
from pathlib import Path

import jax
import jax.numpy as jnp
import numpy as np
from jax.typing import ArrayLike

__all__ = [
    "SURROGATE_LAWS",
    "load_surrogate",
    "surrogate_from_params",
    "surrogate_phi_prime",
]

_Z_MAX = 1e6  # beyond, G = 1 to 1e-6 or better; keeps zeta^M finite in float32
_Y_MAX = 1e9  # r a beyond which phi' ~ 1/r (zeta > Z_MAX, 1/t below float64 rounding)
SURROGATE_LAWS = ("rigid", "wu")
"""Law kinds with shipped surrogate coefficients.

Value: `('rigid', 'wu')`."""
_SQRT_6PI = math.sqrt(6.0 * math.pi)


def _horner(coeffs, x):
    n = len(coeffs)
    out = coeffs[n - 1] * x + coeffs[n - 2] if n > 1 else jnp.zeros_like(x) + coeffs[0]
    for j in range(n - 3, -1, -1):
        out = out * x + coeffs[j]
    return out


def surrogate_phi_prime(r: ArrayLike, k: ArrayLike, params: dict) -> jax.Array:
    r"""Evaluate the surrogate `phi'(r, k)` for given coefficients (module docstring).

    Parameters
    ----------
    r : array_like
        Normalised slip; even, `+-inf` gives 0.
    k : array_like
        `(7/2) mu (1 + e_w) >= 0` (not checked here). `r` and `k` broadcast.
    params : dict
        `{"A": (DA,), "C": (2M-1, DQ+1)}`: `P(x^2) = 1 + x^2 sum_j A_j x^(2j)`; row `i`
        of `C` holds the polynomial in `x` whose square is the `i`-th rational coefficient
        (`a_1..a_M`, then `b_1..b_(M-1)`). Concrete coefficients are folded in as Python
        floats; traced ones (under `grad` in a fit) are differentiated.

    Returns
    -------
    jax.Array
        `phi'` in the broadcast shape of `r` and `k` and their floating dtype (traced
        array coefficients take part in the type promotion).

    Raises
    ------
    KeyError
        If `params` lacks `"A"` or `"C"`.
    TypeError
        For non-numeric `r`, `k` or coefficients (from `jax.numpy`). There is no domain
        check (negative `k` gives a negative value); the checked entry point is
        `jaxbc.effective_specularity(..., method="surrogate")`.
    """
    r, k = jnp.broadcast_arrays(r, k)
    A, C = params["A"], params["C"]
    if not any(isinstance(v, jax.core.Tracer) for v in jax.tree_util.tree_leaves(params)):
        # concrete coefficients: Python floats, folded into the program as constants
        A = [float(v) for v in np.ravel(A)]
        C = [[float(v) for v in row] for row in np.asarray(C)]
    m = (len(C) + 1) // 2
    kc = jnp.minimum(k, 1e15)  # k -> inf: x -> 1; keeps k^2 finite in float32
    h = jnp.sqrt(1.0 + kc * kc)
    w = 1.0 / (1.0 + h)
    x = kc * w
    x2 = x * x
    P = 1.0 + x2 * _horner(A, x2)
    phi0 = (4.0 / (7.0 * math.pi)) * x * P
    a = 2.0 * P * w  # atan(k)/k for the rigid law
    # Far beyond r_c (zeta clamped, t >> 1) phi' is C/r to rounding: evaluated at r_cap and
    # scaled by r_cap/r, so that r^2 (inf beyond 1e154) never enters the value or the gradient
    r = jnp.abs(r)
    far = r * a > _Y_MAX
    r_cap = jnp.where(far, _Y_MAX / a, r)
    scale = jnp.where(far, r_cap / jnp.where(far, r, 1.0), 1.0)
    r = r_cap
    t = (6.0 / math.pi) * (r * a) ** 2  # (r / r_c)^2
    # zeta ~ t / 2 (in units of r_c^2 / 1.5) for r << 1, -> r / r_c for r >> 1: a smooth,
    # even variable for the linear no-sliding decrease of phi' at large k (docs/model.md)
    # sqrt(1 + y^2) - 1 = y * y / (hypot(1, y) + 1): no r^2 (overflows float32 at r ~ 1e19)
    y = math.sqrt(1.5) * r
    zeta = y * (y / (jnp.hypot(1.0, y) + 1.0)) * ((2.0 / math.sqrt(math.pi)) * a)
    zc = jnp.minimum(zeta, _Z_MAX)
    c = [_horner(C[i], x) for i in range(len(C))]
    # numerator 1 + a_1 z + ... + a_M z^M and denominator 1 + b_1 z + ... + a_M z^M
    # (coefficients of z^0..z^M); for z > 1 both divided by z^M, in u = 1/z: the quotient
    # rule's denominator squared (z^(2M) ~ 1e60 at z = 1e6) overflowed float32 (NaN second
    # derivatives at r ~ 1e4..1e6)
    num_c = [1.0] + c[:m]
    den_c = [1.0] + c[m:] + [c[m - 1]]
    big = zc > 1.0
    u = 1.0 / jnp.where(big, zc, 1.0)
    zs = jnp.where(big, 1.0, zc)

    def poly(coefs, z):
        out = coefs[-1]
        for ci in coefs[-2::-1]:
            out = out * z + ci
        return out

    G = jnp.where(
        big, poly(num_c[::-1], u) / poly(den_c[::-1], u), poly(num_c, zs) / poly(den_c, zs)
    )
    return phi0 * G * jax.lax.rsqrt(1.0 + t) * scale


def _data_path(law: str) -> Path:
    return Path(str(resources.files("jaxbc") / "data" / f"surrogate_{law}.json"))


@functools.cache
def load_surrogate(law: str = "rigid") -> dict:
    """The shipped surrogate record for `law` (`jaxbc/data/surrogate_<law>.json`).

    Parameters
    ----------
    law : str
        Law name, one of :data:`SURROGATE_LAWS`.

    Returns
    -------
    dict
        The JSON record (`form`, `law`, `kinematics`, `reference_method`, `A`,
        `C`, `k_fit_range`, `max_rel_error`, `fit_seconds`) plus `params`, the
        coefficients as `{"A": tuple, "C": tuple of tuples}` for
        :func:`surrogate_phi_prime`. Cached: every call for one `law` returns the same dict
        object, so do not modify it.

    Raises
    ------
    ValueError
        If no surrogate is shipped for `law`.
    TypeError
        If `law` is unhashable (the result is cached per `law`).
    """
    path = _data_path(law)
    if not path.exists():
        raise ValueError(f"no surrogate shipped for law {law!r} (expected {path.name}).")
    rec = json.loads(path.read_text())
    rec["params"] = {"A": tuple(rec["A"]), "C": tuple(tuple(row) for row in rec["C"])}
    return rec


def surrogate_from_params(params: dict) -> Callable:
    """`fn(r, k)` evaluating the surrogate with fixed `params`.

    Parameters
    ----------
    params : dict
        Surrogate coefficients `{"A", "C"}` (see :func:`surrogate_phi_prime`); held by
        reference, not copied or checked.

    Returns
    -------
    callable
        `fn(r, k) = surrogate_phi_prime(r, k, params)`.

    Raises
    ------
    Nothing beyond what calling `fn` raises, as :func:`surrogate_phi_prime` does
    (`KeyError` for missing `"A"` or `"C"`, `TypeError` for non-numeric input).
    """
    return lambda r, k: surrogate_phi_prime(r, k, params)
