"""Methods for ``phi'(r, k)`` as objects (docs/model.md, Eq. 39–44).

Each method is a frozen dataclass registered as a JAX pytree, so it can be passed through
``jit`` and differentiated in its array fields (``Fit.phi0``); its other fields (``nodes``) are
static. A method states which collision laws and kinematics it supports and on which range of
``k`` it is valid; :func:`jaxbc.effective_specularity` enforces both. Strings (``"exact"``,
``"quadrature"``, ...) are aliases of the default instances; ``"auto"`` is :func:`auto_method`.
Nothing here is registered at import: the methods are the classes below.
"""

from __future__ import annotations

import math
from typing import Any, ClassVar

import jax.numpy as jnp

from jaxbc._src.domain import check_range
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
]

KINEMATICS = ("planar", "full")
_INF = math.inf


class Method:
    """A way of computing ``phi'(r, k)``: what it supports and where it is valid.

    Subclasses set :attr:`name`, :attr:`laws` (law kinds ``"rigid"``, ``"wu"``, ``"user"``) and
    :attr:`kinematics`, and implement :meth:`evaluate`. :meth:`k_range` gives the closed
    interval of ``k`` on which the method is stated valid for a law kind.
    """

    name: ClassVar[str] = "method"
    laws: ClassVar[tuple[str, ...]] = ()
    kinematics: ClassVar[tuple[str, ...]] = ("planar",)
    #: Whether the upper end of :meth:`k_range` is excluded.
    k_hi_open: ClassVar[bool] = False
    #: What to use instead outside :meth:`k_range`.
    instead: ClassVar[str] = "'exact' (rigid, planar) or 'quadrature'"

    def k_range(self, law_kind: str) -> tuple[float, float]:
        """Closed interval of ``k`` on which this method is valid for ``law_kind``."""
        return (0.0, _INF)

    def supports(self, law_kind: str, kinematics: str) -> bool:
        """True when this method can evaluate ``phi'`` for the law kind and kinematics."""
        return law_kind in self.laws and kinematics in self.kinematics

    def evaluate(self, r, k, law, kinematics: str):
        """``phi'(r, k)`` for arrays of one floating dtype, already checked; override."""
        raise NotImplementedError

    def __call__(self, r, k=None, *, law="rigid", kinematics: str = "planar"):
        """``jaxbc.effective_specularity(r, k, law=law, kinematics=kinematics, method=self)``."""
        from jaxbc._src.methods.specularity import effective_specularity

        return effective_specularity(r, k, law=law, kinematics=kinematics, method=self)


@pytree
class Exact(Method):
    """The exact closed form for the rigid body with the planar step, for all ``k >= 0``.

    Owen's-T form of docs/model.md, evaluated to rounding (:func:`jaxbc.exact.phi_prime_exact`).
    """

    name: ClassVar[str] = "exact"
    laws: ClassVar[tuple[str, ...]] = ("rigid",)

    def evaluate(self, r, k, law, kinematics):
        from jaxbc._src.methods.exact import phi_prime_exact

        return phi_prime_exact(r, k)


@pytree
class Series(Method):
    """The paper's series Eq. 42 (= Eq. A5), rigid body, planar step; valid for ``k < 1``.

    Its error grows with ``k`` (about 1e-3 at ``k = 0.1``, tens of percent near ``k = 1``);
    beyond ``k = 1`` it diverges, so ``k >= 1`` is refused.
    """

    name: ClassVar[str] = "series"
    laws: ClassVar[tuple[str, ...]] = ("rigid",)
    instead: ClassVar[str] = "'exact'"

    def k_range(self, law_kind):
        return (0.0, 1.0)

    k_hi_open: ClassVar[bool] = True

    def evaluate(self, r, k, law, kinematics):
        from jaxbc._src.methods.correlations import phi_prime_series

        return phi_prime_series(r, k)


@pytree
class Fit(Method):
    """The working expression Eq. 43, as MFiX's ``PHIP_JJ`` evaluates it.

    Parameters
    ----------
    phi0 : array_like, optional
        ``phi'_0`` (MFiX's ``PHIP0``), ``0 <= phi0 <= 1/7``; default Eq. 44 with MFiX's
        ``2k/(7 pi)`` below ``k = 0.2``, which is valid for ``0 <= k <= 10`` only (Eq. 44 turns
        negative beyond). With a given ``phi0`` every ``k >= 0`` is accepted.
    """

    name: ClassVar[str] = "fit"
    laws: ClassVar[tuple[str, ...]] = ("rigid",)
    instead: ClassVar[str] = "'exact', or Fit(phi0=...) with phi'(0, k) = 2 atan(k)/(7 pi)"
    phi0: Any = None

    def __post_init__(self):
        if self.phi0 is not None:
            object.__setattr__(self, "phi0", check_range("phi0", self.phi0, 0.0, 1.0 / 7.0))

    def k_range(self, law_kind):
        return (0.0, 10.0) if self.phi0 is None else (0.0, _INF)

    def evaluate(self, r, k, law, kinematics):
        from jaxbc._src.methods.correlations import phi_prime_fit

        phi0 = None if self.phi0 is None else jnp.asarray(self.phi0, r.dtype)
        return phi_prime_fit(r, k, phi0)


@pytree(meta=("nodes",))
class Quadrature(Method):
    """Quadrature of the integral definition Eq. 39–41, for any law and both kinematics.

    Parameters
    ----------
    nodes : int, optional
        Nodes of the outer (and each inner) rule, one of
        :data:`jaxbc.quadrature.QUADRATURE_SIZES`; default per law and kinematics
        (:data:`jaxbc.quadrature.DEFAULT_NODES`).
    """

    name: ClassVar[str] = "quadrature"
    laws: ClassVar[tuple[str, ...]] = ("rigid", "wu", "user")
    kinematics: ClassVar[tuple[str, ...]] = KINEMATICS
    nodes: int | None = None

    def __post_init__(self):
        if self.nodes is not None:
            from jaxbc._src.methods.quadrature import check_nodes

            check_nodes(self.nodes)

    def evaluate(self, r, k, law, kinematics):
        from jaxbc._src.methods.quadrature import quadrature_phi_prime

        return quadrature_phi_prime(r, k, law, kinematics, self.nodes)


@pytree
class Surrogate(Method):
    """The smooth fitted surrogate of :mod:`jaxbc.surrogate`, planar step.

    Rigid body: exact at ``r = 0`` and as ``r -> inf`` and valid for all ``k >= 0`` (5.4e-4 for
    ``0.01 <= k <= 10``, 2.6e-3 up to ``k = 1000``). Wu et al.: fitted on ``k <= 10`` only (9.9e-4
    there, 9.7e-2 at ``k = 100``), so ``k > 10`` is refused.
    """

    name: ClassVar[str] = "surrogate"
    laws: ClassVar[tuple[str, ...]] = ("rigid", "wu")
    instead: ClassVar[str] = "'quadrature'"

    def k_range(self, law_kind):
        return (0.0, 10.0) if law_kind == "wu" else (0.0, _INF)

    def evaluate(self, r, k, law, kinematics):
        from jaxbc._src.methods.surrogate import load_surrogate, surrogate_phi_prime

        return surrogate_phi_prime(r, k, load_surrogate(law.kind)["params"])


_ALIASES: dict[str, type[Method]] = {
    cls.name: cls for cls in (Exact, Series, Fit, Quadrature, Surrogate)
}
#: Names accepted for ``method=``.
METHOD_NAMES: tuple[str, ...] = ("auto", *_ALIASES)


def auto_method(law_kind: str, kinematics: str) -> Method:
    """The method ``method="auto"`` picks: the most accurate one for the law and kinematics.

    ``Exact()`` for the rigid body with the planar step (exact to rounding); ``Quadrature()``
    otherwise (1e-10 or better at its default nodes).
    """
    if law_kind == "rigid" and kinematics == "planar":
        return Exact()
    return Quadrature()


def as_method(method, law_kind: str, kinematics: str, *, nodes=None, phi0=None) -> Method:
    """Resolve ``method`` (a :class:`Method` or a name) for a law kind and kinematics.

    ``nodes`` and ``phi0`` are options of a method given by name (``"quadrature"`` and
    ``"fit"``); with any other method, or with a method object, they conflict.

    Raises
    ------
    ValueError
        For an unknown name, an option the method does not take, or a method that does not
        support the law or kinematics (the message lists those that do).
    """
    if not isinstance(kinematics, str) or kinematics not in KINEMATICS:
        raise ValueError(f"unknown kinematics {kinematics!r}; choose one of: 'planar', 'full'.")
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
    if not m.supports(law_kind, kinematics):
        able = [n for n, cls in _ALIASES.items() if cls().supports(law_kind, kinematics)]
        raise ValueError(
            f"method {m.name!r} does not support law={law_kind!r} with kinematics="
            f"{kinematics!r}; it supports laws {list(m.laws)} with kinematics "
            f"{list(m.kinematics)}. Available here: {able}."
        )
    return m
