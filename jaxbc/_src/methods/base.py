"""Methods for `phi'(r, k)` as objects (docs/model.md, Eq. 39–44).

Each method is a frozen dataclass registered as a JAX pytree, so it can be passed through
`jit` and differentiated in its array fields (`Fit.phi0`); its other fields (`nodes`) are
static. A method states which collision laws and kinematics it supports and on which range of
`k` it is valid; :func:`jaxbc.effective_specularity` enforces both (the range by
:meth:`Method.check_k`, the one rule and message). Every method, a wall model included, is
called as `method(r, k, law=..., kinematics=...)`; inside the solvers :meth:`Method.partials`
gives the value and its derivatives in one pass. What a method needs of a law it asks the law
(`polynomial`, `no_sliding_limit`, `phi_prime_bound`, `psi_sat`, `psi_breaks`). Strings (`"exact"`,
`"quadrature"`, ...) are aliases of the default instances; `"auto"` is :func:`auto_method`.
Nothing here is registered at import: the methods are the classes below.
"""

from __future__ import annotations

import abc
import math
from typing import Any, ClassVar

import jax.numpy as jnp
import numpy as np
from jax.typing import ArrayLike

from jaxbc._src.collision import law_kind
from jaxbc._src.domain import UNKNOWN, check_range, in_float32, nan_where, value_now
from jaxbc._src.kinematics import KINEMATICS, Kinematics, check_kinematics
from jaxbc._src.methods import evaluation
from jaxbc._src.methods.correlations import phi_prime_fit, phi_prime_series
from jaxbc._src.methods.exact import partials_finite, phi_prime_exact_unchecked
from jaxbc._src.methods.quadrature import check_nodes, quadrature_phi_prime
from jaxbc._src.methods.surrogate import load_surrogate, surrogate_phi_prime
from jaxbc._src.pytree import pytree

__all__ = [
    "KINEMATICS",
    "METHOD_NAMES",
    "Exact",
    "Fit",
    "Method",
    "Quadrature",
    "Series",
    "Surrogate",
    "as_method",
    "auto_method",
    "forward_partials",
    "no_sliding_limit",
    "phi_prime_bound",
]

_INF = math.inf


def _law_of(law) -> Any:
    """A law for a law or a kind name (`"rigid"`, `"wu"`; anything else: `None`, a user law)."""
    if isinstance(law, str):
        from jaxbc._src.collision import resolve_law

        return resolve_law(law) if law in ("rigid", "wu") else None
    return law


def no_sliding_limit(law) -> float:
    r"""`phi'(r, k)` as `k -> inf` at finite `r`: the wall on which no collision slides.

    Every impact angle `psi = 7|w|/(k t)` tends to 0, so `a g(7|w|/a) -> 7 g'(0) |w|` and
    (D) of docs/model.md gives `phi' -> g'(0)` for both kinematics and every `r`: `1/7`
    for the rigid body (`g = psi/7`), `0.094` (the linear coefficient of Eq. 21) for Wu
    et al. A user law does not state `g'(0)`: NaN. The law's own
    :attr:`~jaxbc.collision.CollisionLaw.no_sliding_limit`.

    Parameters
    ----------
    law : str or collision law
        A law, or its kind `"rigid"`, `"wu"` or `"user"`.

    Returns
    -------
    float
        The limit (NaN for a user law).

    Raises
    ------
    Nothing: an unknown kind is treated as a user law.
    """
    return float(getattr(_law_of(law), "no_sliding_limit", math.nan))


def phi_prime_bound(law) -> float:
    r"""Upper bound of `phi'(r, k)` over all `r` and `k`: `sup_psi g(psi)/psi`.

    With `h(x) = a g(7x/a)` and `h(x) <= L x` (`L = 7 sup g(psi)/psi`), the inner mean of
    (D) (docs/model.md) is `M = int_0^inf h(x) [N(x-v) - N(x+v)] dx <= L v` (the bracket is
    positive; the Bessel form of the full kinematics likewise), so `phi' <= L/7`. Rigid body:
    `1/7`, attained as `k -> inf`. Wu et al.: the maximum of
    `0.094 + 0.0563 psi - 0.0074 psi^2` (at `psi = 3.80`, below `psi_crit` for
    `0 <= nu <= 0.5`), 0.2011: compliant contacts give more than the no-sliding limit 0.094
    at finite `k` (`phi'(0, 5) = 0.148`). User laws: `inf` (not known). The law's own
    :attr:`~jaxbc.collision.CollisionLaw.phi_prime_bound`.

    Parameters
    ----------
    law : str or collision law
        A law, or its kind `"rigid"`, `"wu"` or `"user"`.

    Returns
    -------
    float
        The bound.

    Raises
    ------
    Nothing: an unknown kind is treated as a user law.
    """
    return float(getattr(_law_of(law), "phi_prime_bound", math.inf))


def _kind(law) -> str:
    """The kind of a law, or the kind itself."""
    return law if isinstance(law, str) else law_kind(law)


def forward_partials(f, r, k, with_r: bool, with_k: bool):
    """`(f(r, k), df/dr, df/dk)` of an elementwise `f` by forward mode, `None` for a derivative
    not asked for; with both, the two directions are one batched tangent (`vmap` over the
    tangents), so the value and every shared subexpression are traced once."""
    import jax

    if not (with_r or with_k):
        return f(r, k), None, None
    one, zero = jnp.ones_like(r), jnp.zeros_like(r)
    if not with_k:
        phi, dr = jax.jvp(lambda r_: f(r_, k), (r,), (one,))
        return phi, dr, None
    if not with_r:
        phi, dk = jax.jvp(lambda k_: f(r, k_), (k,), (one,))
        return phi, None, dk
    basis = (jnp.stack([one, zero]), jnp.stack([zero, one]))
    phi, d = jax.vmap(lambda tr, tk: jax.jvp(f, (r, k), (tr, tk)), out_axes=(None, 0))(*basis)
    return phi, d[0], d[1]


class Method(abc.ABC):
    """A way of computing `phi'(r, k)`: what it supports and where it is valid (abstract).

    Subclasses set :attr:`name`, :attr:`laws` (law kinds `"rigid"`, `"wu"`, `"user"`) and
    :attr:`supported_kinematics`, and implement :meth:`evaluate` (a subclass without it
    cannot be instantiated). :meth:`k_range` gives the closed
    interval of `k` on which the method is stated valid for a law kind.

    Calling an instance, `method(r, k, law=..., kinematics=...)`, is
    :func:`jaxbc.effective_specularity` with `method=` that instance: one signature for every
    method, the wall model (:class:`jaxbc.WallModel`, whose default law is its own) included.
    Inside the solvers :meth:`partials` gives the value and its derivatives in one pass, and
    :meth:`check_k` / :meth:`mask_k` hold the one rule for the range of `k`.

    Raises
    ------
    ValueError
        Calling an instance raises what :func:`jaxbc.effective_specularity` raises: `k`
        outside :meth:`k_range` (concrete; NaN under `jit`), a law or kinematics the method
        does not support, `k` missing with a law name or given with a law instance whose
        own `k` differs, non-numeric input.
    """

    name: ClassVar[str] = "method"
    laws: ClassVar[tuple[str, ...]] = ()
    supported_kinematics: ClassVar[tuple[str, ...]] = ("planar",)
    #: Whether the upper end of :meth:`k_range` is excluded.
    k_hi_open: ClassVar[bool] = False
    #: What to use instead outside :meth:`k_range`.
    instead: ClassVar[str] = "'exact' (rigid, planar) or 'quadrature'"

    def k_range(self, law) -> tuple[float, float]:
        """Closed interval of `k` on which this method is valid for `law` (a law or its
        kind, as every range hook takes it)."""
        return (0.0, _INF)

    def supports(self, law_kind: str, kinematics: str) -> bool:
        """True when this method can evaluate `phi'` for the law kind and kinematics."""
        return law_kind in self.laws and kinematics in self.supported_kinematics

    @abc.abstractmethod
    def evaluate(self, r, k, law, kinematics: str):
        """`phi'(r, k)` for arrays of one floating dtype, already checked."""

    def partials(self, r, k, law, kinematics: str, with_r: bool = True, with_k: bool = False):
        """`(phi', d phi'/dr, d phi'/dk)` at finite `r`, `k` in one pass, `None` for a
        derivative not asked for: what the solvers' wall evaluates and differentiates
        (:func:`jaxbc._src.methods.evaluation.phi_prime_in_range`).

        The default is :meth:`evaluate` and its forward-mode derivatives
        (:func:`forward_partials`); methods override it where their own expression gives the
        partials in a smaller program.
        """
        return forward_partials(
            lambda r_, k_: self.evaluate(r_, k_, law, kinematics), r, k, with_r, with_k
        )

    def check_k(self, k, law, name: str = "k"):
        """`k` checked against :meth:`k_range` for `law` (a law or its kind): the one rule and
        message of every entry point (:func:`jaxbc.effective_specularity`, the solvers'
        walls).

        Raises
        ------
        ValueError
            For a concrete `k` outside the range, naming `name`, the range, the method and
            (for a finite upper end) what to use instead. Traced entries outside become NaN.
        """
        kind = _kind(law)
        lo, hi = self.k_range(kind)
        hint = ""
        if math.isfinite(hi):
            hint = (
                f"That is the stated range of method {self.name!r} for law {kind!r}; "
                f"outside it use {self.instead}."
            )
        return check_range(name, k, lo, hi, hi_open=self.k_hi_open, hint=hint)

    def mask_k(self, k, law):
        """`k` with NaN where it is outside :meth:`k_range` for `law`, without raising (a
        solver's wall, checked once by :meth:`check_k`)."""
        lo, hi = self.k_range(law)
        bad = k < lo
        if math.isfinite(hi):
            bad = bad | ((k >= hi) if self.k_hi_open else (k > hi))
        return nan_where(bad, k)

    def k_inf_limit(self, law, kinematics: str, dtype):
        """`phi'` at `k = inf` and finite `r` (:func:`no_sliding_limit`); override where
        the method's own expression has another limit."""
        return jnp.asarray(no_sliding_limit(law), dtype)

    def own_kinematics(self) -> str | None:
        """The kinematics this method is tied to (a wall model's), or `None`."""
        return None

    def check_wall(self, k, law, by_name: bool) -> None:
        """Raise `ValueError` if this method cannot serve the wall `(k, law)` (a wall model:
        its own wall only; `by_name`: the law was given by name, with `k`); every law its
        :attr:`laws` name, by default."""
        return None

    def default_law(self):
        """The law a call without `law=` uses: `"rigid"` (a wall model: its own law)."""
        return "rigid"

    def require(self, law_kind: str, kinematics: str) -> None:
        """Raise `ValueError` unless this method :meth:`supports` the law kind and kinematics
        (the message lists the methods that do)."""
        if not self.supports(law_kind, kinematics):
            able = [n for n, cls in _ALIASES.items() if cls().supports(law_kind, kinematics)]
            raise ValueError(
                f"method {self.name!r} does not support law={law_kind!r} with kinematics="
                f"{kinematics!r}; it supports laws {list(self.laws)} with kinematics "
                f"{list(self.supported_kinematics)}. Available here: {able}."
            )

    @in_float32
    def __call__(self, r, k=None, *, law=None, kinematics: Kinematics | None = None):
        """`phi'(r, k)`: :func:`jaxbc.effective_specularity` with `method=` this method, the
        one call signature of every method; `law=None` is :meth:`default_law` (a wall
        model's own law, whose `k` may then be given or left out)."""
        return evaluation.call(self, r, k, law, kinematics)


@pytree
class Exact(Method):
    """The exact closed form for the rigid body with the planar step, for all `k >= 0`.

    Owen's-T form of docs/model.md, evaluated to rounding (:func:`jaxbc.exact.phi_prime_exact`).
    Takes no parameters.

    Raises
    ------
    ValueError
        Construction raises nothing. Calling it raises as :func:`jaxbc.effective_specularity`
        does, in particular for concrete `k < 0` (NaN under `jit`) and for a law other
        than the rigid body or `kinematics="full"`.
    """

    name: ClassVar[str] = "exact"
    laws: ClassVar[tuple[str, ...]] = ("rigid",)

    def evaluate(self, r, k, law, kinematics):
        return phi_prime_exact_unchecked(r, k)

    def partials(self, r, k, law, kinematics, with_r=True, with_k=False):
        return partials_finite(r, k, with_r, with_k)


@pytree
class Series(Method):
    """The paper's series Eq. 42 (= Eq. A5), rigid body, planar step; valid for `k < 1`.

    Its error grows like `k^6` (1.2e-6 at `k = 0.1`, 1.5% at `k = 0.5`, 42% at `k = 0.9`);
    beyond `k = 1` it diverges, so `k >= 1` is refused. Takes no parameters.

    Raises
    ------
    ValueError
        Construction raises nothing. Calling it raises as :func:`jaxbc.effective_specularity`
        does, in particular for concrete `k` outside `[0, 1)` (NaN under `jit`) and for a
        law other than the rigid body or `kinematics="full"`.
    """

    name: ClassVar[str] = "series"
    laws: ClassVar[tuple[str, ...]] = ("rigid",)
    instead: ClassVar[str] = "'exact'"

    def k_range(self, law):
        return (0.0, 1.0)

    k_hi_open: ClassVar[bool] = True

    def evaluate(self, r, k, law, kinematics):
        return phi_prime_series(r, k)


@pytree
class Fit(Method):
    """The working expression Eq. 43, as MFiX's `PHIP_JJ` evaluates it.

    Parameters
    ----------
    phi0 : array_like, optional
        `phi'_0` (MFiX's `PHIP0`), `0 <= phi0 <= 1/7`; default Eq. 44 with MFiX's
        `2k/(7 pi)` below `k = 0.2`, which is valid for `0 <= k <= 10` only (Eq. 44 turns
        negative beyond). With a given `phi0` every `k >= 0` is accepted. A pytree leaf
        (differentiable); it broadcasts with `r` and `k` and is cast to their dtype.

    Raises
    ------
    ValueError
        At construction: a concrete `phi0` outside `[0, 1/7]` or a non-numeric one. Traced
        out-of-range entries, and those of a pytree JAX rebuilt without the constructor
        (`tree_map`), give NaN `phi'` instead.
        Calling it raises as :func:`jaxbc.effective_specularity` does, in particular for
        concrete `k` outside `[0, 10]` without `phi0` or `k < 0` with it (NaN under
        `jit`), and for a law other than the rigid body or `kinematics="full"`.
    """

    name: ClassVar[str] = "fit"
    laws: ClassVar[tuple[str, ...]] = ("rigid",)
    instead: ClassVar[str] = "'exact', or Fit(phi0=...) with phi'(0, k) = 2 atan(k)/(7 pi)"
    phi0: Any = None

    def __post_init__(self):
        if self.phi0 is not None:
            object.__setattr__(self, "phi0", check_range("phi0", self.phi0, 0.0, 1.0 / 7.0))

    def k_range(self, law):
        return (0.0, 10.0) if self.phi0 is None else (0.0, _INF)

    def k_inf_limit(self, law, kinematics, dtype):
        # Eq. 43 as k -> inf: the branch point r_b -> inf and the slope -> 0, so phi' -> phi0
        # (only reached with a given phi0: Eq. 44 is refused beyond k = 10)
        phi0 = math.nan if self.phi0 is None else self.phi0
        return jnp.asarray(phi0, dtype)

    def evaluate(self, r, k, law, kinematics):
        if self.phi0 is None:
            return phi_prime_fit(r, k)
        phi0 = jnp.asarray(self.phi0, r.dtype)
        # out of range (NaN from the constructor under jit, or any value in a rebuilt tree):
        # Eq. 43's branch test would hide a NaN, and 0.5 would give phi'(0) = 0.5
        bad = ~((phi0 >= 0.0) & (phi0 <= 1.0 / 7.0))
        return nan_where(bad, phi_prime_fit(r, k, phi0))


@pytree(meta=("nodes",))
class Quadrature(Method):
    """Quadrature of the integral definition Eq. 39–41, for any law and both kinematics.

    Parameters
    ----------
    nodes : int, optional
        Nodes of the outer (and each inner) rule, one of
        :data:`jaxbc.quadrature.QUADRATURE_SIZES`; default per law and kinematics
        (:data:`jaxbc.quadrature.DEFAULT_NODES`). Static (part of the pytree structure).

    Raises
    ------
    ValueError
        At construction, for `nodes` that is not `None` or an int in
        :data:`jaxbc.quadrature.QUADRATURE_SIZES` (a `bool` is refused). Calling it raises as
        :func:`jaxbc.effective_specularity` does, in particular for concrete `k < 0` (NaN
        under `jit`) and, in eager mode, for a user law whose `g` is not finite or is
        negative at the quadrature points (NaN under `jit`).
    """

    name: ClassVar[str] = "quadrature"
    laws: ClassVar[tuple[str, ...]] = ("rigid", "wu", "user")
    supported_kinematics: ClassVar[tuple[str, ...]] = KINEMATICS
    nodes: int | None = None

    def __post_init__(self):
        if self.nodes is not None:
            check_nodes(self.nodes)

    def evaluate(self, r, k, law, kinematics):
        return quadrature_phi_prime(r, k, law, kinematics, self.nodes)

    def partials(self, r, k, law, kinematics, with_r=True, with_k=False):
        def f(r_, k_):
            return quadrature_phi_prime(r_, k_, law, kinematics, self.nodes, rolled=True)

        return forward_partials(f, r, k, with_r, with_k)


@pytree
class Surrogate(Method):
    """The smooth fitted surrogate of :mod:`jaxbc.surrogate`, planar step.

    Rigid body: exact as `r -> inf`, within 1e-4 of `2 atan(k)/(7 pi)` at `r = 0` for
    `k <= 10` (a fitted polynomial; 1e-3 beyond), clamped to `1/7`, valid for all `k >= 0` (5.3e-4
    for `0.01 <= k <= 10`, 2.9e-3 up to `k = 100`, 3.3e-3 up to `k = 1000`). Wu et al.:
    fitted on `k <= 10` only (9.9e-4 for `0.01 <= k <= 10`, 1.02e-3 as `k -> 0`, 9.7e-2 at
    `k = 100`), so `k > 10` is refused, and at `nu = 0.3` only (Eq. 21's `nu`; its
    coefficients do not depend on `nu`), so a :class:`~jaxbc.WuEtAl` with another `nu` is
    refused (`nu` compared in float32). Takes no parameters: the coefficients are the shipped
    ones (:func:`jaxbc.surrogate.load_surrogate`).

    Raises
    ------
    ValueError
        Construction raises nothing. Calling it raises as :func:`jaxbc.effective_specularity`
        does, in particular for concrete `k < 0`, or `k > 10` with the Wu et al. law (NaN
        under `jit`), a Wu et al. law whose `nu` is known (concrete, or an eager `grad`'s
        tracer) and not 0.3, naming `nu` and the quadrature or a wall model to use instead
        (NaN under `jit`), and for a user law or `kinematics="full"`.
    """

    name: ClassVar[str] = "surrogate"
    laws: ClassVar[tuple[str, ...]] = ("rigid", "wu")
    instead: ClassVar[str] = "'quadrature'"

    def k_range(self, law):
        return (0.0, 10.0) if _kind(law) == "wu" else (0.0, _INF)

    def check_wall(self, k, law, by_name):
        """Raise `ValueError` for a Wu et al. law whose `nu` is known now and is not 0.3."""
        if law_kind(law) != "wu":
            return
        nu = value_now(law.nu)
        if nu is UNKNOWN:
            return  # traced: evaluate gives NaN
        bad = ~_fitted_nu(np.asarray(nu)) & ~np.isnan(nu)
        if np.any(bad):
            got = np.ravel(np.asarray(nu)[bad] if np.ndim(nu) else nu)[0].item()
            raise ValueError(
                f"nu must be {_SURROGATE_NU} for method 'surrogate' (its Wu et al. "
                f"coefficients were fitted there only); got {got!r}. For another nu use "
                "method='quadrature' or jaxbc.wall_model(law)."
            )

    def evaluate(self, r, k, law, kinematics):
        phi = surrogate_phi_prime(r, k, load_surrogate(law.kind)["params"])
        # the fitted phi'(0, k) overshoots the bound by up to 9e-4 for k >~ 600 (rigid)
        phi = jnp.minimum(phi, law.phi_prime_bound)
        if law_kind(law) == "wu":  # fitted at nu = 0.3 only: NaN elsewhere (under jit)
            phi = nan_where(~_fitted_nu(jnp.asarray(law.nu)), phi)
        return phi


#: The Poisson ratio the Wu et al. surrogate was fitted for (that of Eq. 21).
_SURROGATE_NU = 0.3


def _fitted_nu(nu):
    """`nu == 0.3` to float32 rounding (a float32 law cast to float64 stays accepted)."""
    xp = jnp if isinstance(nu, jnp.ndarray) else np
    return nu.astype(np.float32) == xp.float32(_SURROGATE_NU)


_ALIASES: dict[str, type[Method]] = {
    cls.name: cls for cls in (Exact, Series, Fit, Quadrature, Surrogate)
}
METHOD_NAMES: tuple[str, ...] = ("auto", *_ALIASES)
"""Names accepted for `method=`: `"auto"` (:func:`auto_method`) and the name of each method
class (:class:`Exact`, :class:`Series`, :class:`Fit`, :class:`Quadrature`, :class:`Surrogate`).

Value: `('auto', 'exact', 'series', 'fit', 'quadrature', 'surrogate')`."""


def auto_method(law_kind: str, kinematics: str) -> Method:
    """The method `method="auto"` picks: the most accurate one for the law and kinematics.

    `Exact()` for the rigid body with the planar step (exact to rounding); `Quadrature()`
    otherwise (at its default nodes 6.9e-12 rigid planar, 3.2e-12 Wu planar, 2.5e-10 full
    kinematics).

    Parameters
    ----------
    law_kind : str
        Kind of collision law: `"rigid"`, `"wu"` or `"user"` (`CollisionLaw.kind`).
    kinematics : str
        `"planar"` or `"full"`.

    Returns
    -------
    Method
        A new `Exact()` for `("rigid", "planar")`, a new `Quadrature()` for any other
        pair.

    Raises
    ------
    Nothing: the arguments are not validated here (any other pair, even an unknown name,
    gives `Quadrature()`); :func:`as_method` validates them.
    """
    if law_kind == "rigid" and kinematics == "planar":
        return Exact()
    return Quadrature()


def as_method(
    method: str | Method,
    law_kind: str,
    kinematics: str,
    *,
    nodes: int | None = None,
    phi0: ArrayLike | None = None,
) -> Method:
    """Resolve `method` (a :class:`Method` or a name) for a law kind and kinematics.

    `nodes` and `phi0` are options of a method given by name (`"quadrature"` and
    `"fit"`); with any other method, or with a method object, they conflict.

    Parameters
    ----------
    method : str or Method
        A method object, or one of :data:`METHOD_NAMES` (`"auto"` is :func:`auto_method`).
    law_kind : str
        Kind of collision law, `"rigid"`, `"wu"` or `"user"`.
    kinematics : {"planar", "full"}
        Kinematics of the average (Eq. 40 step or not).
    nodes : int, optional
        `Quadrature(nodes=...)`: only with `"quadrature"` (or `"auto"` where it picks
        quadrature); one of :data:`jaxbc.quadrature.QUADRATURE_SIZES`.
    phi0 : array_like, optional
        `Fit(phi0=...)`: only with `"fit"`; `0 <= phi0 <= 1/7`.

    Returns
    -------
    Method
        The method object itself, or a new instance of the named method (with the options).

    Raises
    ------
    ValueError
        For an unknown name or kinematics, an option the method does not take (or any option
        with a method object), a method that does not support the law or kinematics (the
        message lists those that do), or an option value the method refuses (`nodes` not
        shipped; concrete `phi0` outside `[0, 1/7]` or non-numeric).
    """
    check_kinematics(kinematics)
    options = {"nodes": nodes, "phi0": phi0}
    given = [name for name, v in options.items() if v is not None]
    if isinstance(method, Method):
        if given:
            raise ValueError(
                f"{given[0]}= conflicts with method={method!r}: pass the option to the method "
                "object, e.g. Quadrature(nodes=32) or Fit(phi0=0.1)."
            )
        m = method
    elif isinstance(method, str) and method in METHOD_NAMES:
        m = auto_method(law_kind, kinematics) if method == "auto" else None
        takes = {"quadrature": "nodes", "fit": "phi0"}
        name = m.name if m is not None else method
        for opt in given:
            if takes.get(name) != opt:
                raise ValueError(
                    f"{opt}= is an option of method="
                    f"{'quadrature' if opt == 'nodes' else 'fit'!r} only; "
                    f"it conflicts with method={method!r}"
                    + (f" (which picks {name!r} here)" if method == "auto" else "")
                    + "."
                )
        if m is None:
            cls = _ALIASES[method]
            m = cls(**{k: v for k, v in options.items() if v is not None})
        elif given:
            m = type(m)(**{k: v for k, v in options.items() if v is not None})
    else:
        raise ValueError(
            f"unknown method {method!r}; choose one of {list(METHOD_NAMES)} or pass a method "
            "object (jaxbc.methods.Exact(), Quadrature(nodes=...), Fit(phi0=...), ...)."
        )
    m.require(law_kind, kinematics)
    return m
