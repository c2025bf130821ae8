r"""Monte Carlo estimate of the effective specularity coefficient (Eq. 35–41, docs/model.md).

Particles approaching the wall are drawn from the isotropic Maxwellian (Eq. 36–38) in units of
`sqrt(Theta)`: tangential velocity `(u + C_y, C_z)` with `u = sqrt(3) r`, and normal
velocity `c_n`. Each one collides once with the wall under the given law, which returns the
tangential momentum it gives the wall, `M_t/m = (2k/7) c_n g(|psi|) e_t`, `psi = 7 |c~_t| /
(k c_n)`, `e_t` the direction of the contact-point velocity (Eq. 33–34); with the planar step of
Eq. 40, `c~_t = u + C_y` is a scalar and `e_t = sign(c~_t)`. The component along the slip,
divided by `m u`, is averaged as in docs/model.md:

.. math::

    \phi' = \frac1u \int_{C_x > 0} N_3(C)\, M_t(C)/m \, dC,

the half-range average that is *not* renormalised (`int_0^inf N = 1/2`). The normal speeds are
drawn from the flux-weighted (Rayleigh) density `t exp(-t^2/2)` of the particles that reach the
wall, so each collision carries the weight `1/(sqrt(2 pi) c_n)`: the estimator per particle,
`(2k/7) g(|psi|) (e_t . e_u) / (sqrt(2 pi) u)`, is bounded. For `u >= 1` antithetic pairs
`C_y -> -C_y` are averaged; for `u < 1` the shift `u` is moved into a likelihood-ratio weight,
`E[f(u + C_y)] = E[f(C_y) exp(u C_y - u^2/2)]`, which with the same pairing gives
`f(C) exp(-u^2/2) sinh(u C_y)/u`: regular as `u -> 0` (the score-function limit `E[f C_y]`,
Stein's identity) where the antithetic difference `f(u + C_y) + f(u - C_y)` is lost to
rounding.

:class:`MonteCarlo` is the method (called like every other); :meth:`MonteCarlo.estimate` adds
the standard error by evaluating the value and the error as one method along a last axis, so
that :func:`jaxbc.effective_specularity` checks the input and sets the limits (`r = +-inf`,
`k = inf`, NaN) of both, once.
"""

from __future__ import annotations

import math
from typing import Any, ClassVar, NamedTuple

import jax
import jax.numpy as jnp
import numpy as np
from jax.typing import ArrayLike

from jaxbc._src.collision import CollisionLaw
from jaxbc._src.domain import check_arrays
from jaxbc._src.kinematics import Kinematics
from jaxbc._src.methods.base import KINEMATICS, Method, no_sliding_limit
from jaxbc._src.methods.coefficient import effective_specularity
from jaxbc._src.pytree import pytree

__all__ = ["Estimate", "MonteCarlo"]

_INV_SQRT_2PI = 1.0 / math.sqrt(2.0 * math.pi)
_LR_BELOW = 1.0  # u below which the likelihood-ratio estimator is used


class Estimate(NamedTuple):
    """A Monte Carlo estimate and its standard error (:meth:`MonteCarlo.estimate`).

    A named tuple (a pytree): `value, stderr = MonteCarlo(key).estimate(r, k)` unpacks it.

    Parameters
    ----------
    value : jax.Array
        The estimate of `phi'`, as :class:`MonteCarlo` called gives it.
    stderr : jax.Array
        Its standard error (one standard deviation of the estimate), same shape and dtype;
        0 where the value is a limit (`r = +-inf`, `k = inf`, `k = 0`), NaN where the value
        is NaN.

    Raises
    ------
    Nothing: a plain container.
    """

    value: jax.Array
    stderr: jax.Array


def _check_n_samples(n) -> int:
    """`n` as an int if it is an integer `>= 4` (two antithetic pairs: the fewest that give a
    standard error); `ValueError` naming `n_samples` otherwise (a `bool` is refused)."""
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or int(n) < 4:
        raise ValueError(
            f"n_samples must be an integer >= 4 (two antithetic pairs, the fewest that give a "
            f"standard error); got {n!r}."
        )
    return int(n)


def _check_key(key):
    """`key` if it is one `jax.random` key: a typed key (`jax.random.key`, shape `()`) or a
    raw one (`jax.random.PRNGKey`, unsigned 32-bit integers of shape `(2,)` or the impl's)."""
    dtype = getattr(key, "dtype", None)
    shape = getattr(key, "shape", None)
    typed = dtype is not None and jnp.issubdtype(dtype, jax.dtypes.prng_key)
    raw = dtype is not None and not typed and np.dtype(dtype) == np.uint32
    if not ((typed and shape == ()) or (raw and len(shape) == 1)):
        raise ValueError(
            "key must be one jax.random key, jax.random.key(seed) or jax.random.PRNGKey(seed) "
            f"(vmap over MonteCarlo for many); got {key!r}."
        )
    return key


def _impulse_per_cn(law, k, c_n, slip):
    """`|M_t| / (m c_n) = (2k/7) g(7 |c~_t| / (k c_n))` (Eq. 21, 34) for one collision."""
    # (|slip| / k) (7 / c_n), not 7 |slip| / (k c_n): k c_n overflows for k near the largest
    # float (inf / inf = NaN at r = 3.4e37, k = 3.4e38 in float32)
    return (2.0 / 7.0) * k * law.g((jnp.abs(slip) / k) * (7.0 / c_n))


def _samples(key, n_pairs: int, dtype):
    """Flux-weighted normal speeds (Rayleigh) and the two tangential fluctuations (standard
    normal) of `n_pairs` particles."""
    k_n, k_y, k_z = jax.random.split(key, 3)
    tiny = jnp.finfo(dtype).tiny
    c_n = jnp.sqrt(-2.0 * jnp.log(jax.random.uniform(k_n, (n_pairs,), dtype, tiny, 1.0)))
    c_y = jax.random.normal(k_y, (n_pairs,), dtype)
    c_z = jax.random.normal(k_z, (n_pairs,), dtype)
    return c_n, c_y, c_z


def _one_point(samples, r, k, law, kinematics):
    """`(estimate, stderr)` at one finite `r` and finite `k >= 0` from the given samples."""
    c_n, c_y, c_z = samples
    n_pairs = c_n.shape[0]
    u = math.sqrt(3.0) * jnp.abs(r)
    ks = jnp.where(k > 0, k, 1.0)

    def along_u(du, cy):
        """Component along the slip of the impulse of a particle with `C_y = du + cy`."""
        wy = du + cy
        if kinematics == "planar":
            return _impulse_per_cn(law, ks, c_n, wy) * jnp.sign(wy)
        speed = jnp.hypot(wy, c_z)
        cos = jnp.where(speed > 0, wy / jnp.where(speed > 0, speed, 1.0), 0.0)
        return _impulse_per_cn(law, ks, c_n, speed) * cos

    # Small u: likelihood ratio. E[f(u + C)] = E[f(C) exp(u C - u^2/2)], and with the pair
    # C -> -C (f odd in C_y) the estimator f(C) exp(-u^2/2) sinh(u C)/u is regular at u -> 0
    # (f(C) C there, Stein's identity); the antithetic difference f(u + C) + f(u - C) below
    # cancels to rounding noise once u << 1 (biased, with a vanishing error bar).
    # Large u: the weights exp(u C) have variance exp(u^2), the antithetic pair does not.
    small = u < _LR_BELOW
    ul = jnp.where(small, u, 0.0)
    x = ul * c_y
    xs = jnp.where(jnp.abs(x) < 1e-4, 1.0, x)
    sinhc = jnp.where(jnp.abs(x) < 1e-4, 1.0 + x * x / 6.0, jnp.sinh(xs) / xs)
    lr = along_u(0.0, c_y) * c_y * sinhc * jnp.exp(-0.5 * ul * ul)
    ua = jnp.where(small, 1.0, u)
    anti = 0.5 * (along_u(ua, c_y) + along_u(ua, -c_y)) / ua
    per_pair = jnp.where(small, lr, anti)
    per_pair = _INV_SQRT_2PI * per_pair  # the flux weight 1/(sqrt(2 pi) c_n) times c_n
    # scaled moments: at k ~ 1e-300 the squares in the variance underflow to a zero error bar
    scale = jax.lax.stop_gradient(jnp.max(jnp.abs(per_pair)))
    scale = jnp.where((scale > 0) & jnp.isfinite(scale), scale, 1.0)
    scaled = per_pair / scale
    est = jnp.mean(scaled) * scale
    # pairs are independent; the unbiased variance of their mean
    err = jnp.std(scaled, ddof=1) * scale / math.sqrt(n_pairs)
    # k = 0: no friction, no tangential impulse (exactly; the samples say 0 +- 0)
    return jnp.where(k > 0, est, 0.0), jnp.where(k > 0, err, 0.0)


def _estimate(mc: MonteCarlo, r, k, law, kinematics):
    """`(estimate, stderr)` of arrays `r`, `k` of one shape and dtype (finite), every entry
    from the same samples (one after another: the memory of one entry's samples)."""
    samples = _samples(mc.key, (mc.n_samples + 1) // 2, r.dtype)
    one = lambda rk: _one_point(samples, rk[0], rk[1], law, kinematics)  # noqa: E731
    if r.ndim == 0:
        return one((r, k))
    est, err = jax.lax.map(one, (r.ravel(), k.ravel()))
    return est.reshape(r.shape), err.reshape(r.shape)


@pytree(meta=("n_samples",))
class MonteCarlo(Method):
    r"""Monte Carlo estimate of `phi'(r, k)`, particle by particle (Eq. 35–41), any law and
    both kinematics, all `k >= 0`: the independent check of the other methods.

    Draws `n_samples` impacting particles (in antithetic pairs), applies the single collision
    law to each (Eq. 14–26, 33–34) and averages the tangential momentum given to the wall as in
    docs/model.md. Called like every method, `MonteCarlo(key)(r, k, law=..., kinematics=...)`
    gives the estimate; :meth:`estimate` gives it with its standard error.

    Every entry of `r` and `k` is estimated from the same samples (common random numbers): each
    entry is unbiased with its own standard error, their errors are correlated, and with the key
    fixed the estimate is a deterministic, piecewise smooth function of `r`, `k` and the law's
    parameters (a sum of the collisions' impulses), so `jax.grad` gives its derivatives
    (those of this estimate, which approach those of `phi'` as `n_samples` grows). The
    estimator switches at `sqrt(3) |r| = 1` (likelihood ratio below, antithetic pairs
    above): the value jumps there by about a standard error.

    Parameters
    ----------
    key : jax.Array
        One `jax.random` key (`jax.random.key(seed)` or `jax.random.PRNGKey(seed)`); a pytree
        leaf, so `vmap` over keys gives independent estimates.
    n_samples : int
        Number of particles, an integer `>= 4` (two antithetic pairs, the fewest that give a
        standard error), rounded up to even. Static (part of the pytree structure). The
        standard error falls like `1/sqrt(n_samples)`: 1e6 gives about 1e-4 of `phi'`.

    Raises
    ------
    ValueError
        At construction, for `key` that is not one key, or `n_samples` that is not an
        integer `>= 4` (a `bool` is refused). Calling it raises as
        :func:`jaxbc.effective_specularity` does, in particular for concrete `k < 0` (NaN under
        `jit`).

    Examples
    --------
    >>> import jax, jaxbc
    >>> mc = jaxbc.methods.MonteCarlo(jax.random.key(0), n_samples=100_000)
    >>> value, stderr = mc.estimate([0.5, 2.0], 1.0, law="wu")
    """

    name: ClassVar[str] = "montecarlo"
    laws: ClassVar[tuple[str, ...]] = ("rigid", "wu", "user")
    supported_kinematics: ClassVar[tuple[str, ...]] = KINEMATICS
    key: Any
    n_samples: int = 1_000_000

    def __post_init__(self):
        _check_key(self.key)
        object.__setattr__(self, "n_samples", _check_n_samples(self.n_samples))

    def evaluate(self, r, k, law, kinematics):
        return _estimate(self, r, k, law, kinematics)[0]

    def estimate(
        self,
        r: ArrayLike,
        k: ArrayLike | None = None,
        *,
        law: str | CollisionLaw | None = None,
        kinematics: Kinematics | None = None,
    ) -> Estimate:
        """The estimate of `phi'(r, k)` and its standard error, in one pass over the samples.

        Parameters
        ----------
        r, k, law, kinematics
            As for :func:`jaxbc.effective_specularity` (`law=None`: `"rigid"`).

        Returns
        -------
        Estimate
            `(value, stderr)`, arrays of the broadcast shape of `r` and `k` in their floating
            dtype. `value` is what calling the method gives. At the limits `r = +-inf`,
            `k = inf` and at `k = 0` the value is exact and `stderr` is 0; NaN input gives NaN.

        Raises
        ------
        ValueError
            As :func:`jaxbc.effective_specularity` does.
        """
        check_arrays(r=r, k=k, optional=("k",))
        last = lambda a: None if a is None else jnp.expand_dims(jnp.asarray(a), -1)  # noqa: E731
        law = self.default_law() if law is None else law
        both = effective_specularity(
            last(r), last(k), law=law, kinematics=kinematics, method=_WithStderr(self)
        )
        return Estimate(both[..., 0], both[..., 1])


@pytree
class _WithStderr(Method):
    """:class:`MonteCarlo` giving `(value, stderr)` along a last axis of length 2, from `r`
    and `k` with a last axis of length 1: :func:`jaxbc.effective_specularity` sets the limits
    of both (`stderr` 0 where the value is a limit, NaN where it is NaN)."""

    name: ClassVar[str] = MonteCarlo.name
    laws: ClassVar[tuple[str, ...]] = MonteCarlo.laws
    supported_kinematics: ClassVar[tuple[str, ...]] = MonteCarlo.supported_kinematics
    mc: MonteCarlo

    def evaluate(self, r, k, law, kinematics):
        est, err = _estimate(self.mc, r[..., 0], k[..., 0], law, kinematics)
        return jnp.stack([est, err], axis=-1)

    def k_inf_limit(self, law, kinematics, dtype):
        return jnp.asarray([no_sliding_limit(law), 0.0], dtype)
