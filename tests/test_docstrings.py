"""Every public function and class documents its Parameters, Returns and Raises (NumPy style).

Public: each name in ``__all__`` of ``jaxbc`` and of its public modules (the API reference
documents exactly these). Required sections, as NumPy-style headings underlined with dashes:

* ``Parameters`` for every function and class whose signature takes parameters (for a class,
  in the class docstring or in ``__init__``'s);
* ``Returns`` (or ``Yields``) for every function, except one annotated ``-> None``;
* ``Raises`` for every function and class.

Exception classes only need a docstring. Constants and modules are not checked here.
"""

from __future__ import annotations

import importlib
import inspect
import re

import jaxbc
from tests.public_api import PUBLIC_MODULES


def _sections(doc: str | None) -> set[str]:
    if not doc:
        return set()
    doc = inspect.cleandoc(doc)
    return set(re.findall(r"^([A-Z][A-Za-z ]+)\n-{3,}\s*$", doc, flags=re.M))


def _takes_parameters(obj) -> bool:
    try:
        sig = inspect.signature(obj)
    except (TypeError, ValueError):
        return True
    return any(p.name not in ("self", "cls") for p in sig.parameters.values())


def _returns_none(fn) -> bool:
    try:
        ann = inspect.signature(fn).return_annotation
    except (TypeError, ValueError):
        return False
    return ann is None or ann == "None"


def _public_callables():
    """``[(public path, object)]``, each object once, under its public module's path first."""
    seen: set[int] = set()
    out = []
    mods = [(f"jaxbc.{m}", importlib.import_module(f"jaxbc.{m}")) for m in PUBLIC_MODULES]
    for modname, mod in [*mods, ("jaxbc", jaxbc)]:
        for name in mod.__all__:
            obj = getattr(mod, name)
            if inspect.ismodule(obj) or not callable(obj) or id(obj) in seen:
                continue
            seen.add(id(obj))
            out.append((f"{modname}.{name}", obj))
    return out


def missing_sections() -> list[str]:
    problems = []
    for path, obj in _public_callables():
        if inspect.isclass(obj):
            doc = obj.__doc__ or ""
            init = obj.__dict__.get("__init__")
            have = _sections(doc) | _sections(getattr(init, "__doc__", None))
            if issubclass(obj, BaseException):
                need = [] if doc.strip() else ["docstring"]  # never in ``have``
            else:
                need = ["Parameters"] if _takes_parameters(obj) else []
                need.append("Raises")
        else:
            doc = getattr(obj, "__doc__", None) or ""
            have = _sections(doc)
            need = ["Parameters"] if _takes_parameters(obj) else []
            if not _returns_none(obj) and not have & {"Returns", "Yields"}:
                need.append("Returns")
            need.append("Raises")
        lacking = [s for s in need if s not in have]
        if lacking:
            problems.append(f"{path}: {', '.join(lacking)}")
    return problems


def test_the_checker_sees_numpy_sections():
    def documented(x):
        """Do it.

        Parameters
        ----------
        x : float
            A number.

        Returns
        -------
        float
            The number.

        Raises
        ------
        ValueError
            Never.
        """
        return x

    def bare(x):
        """Do it."""
        return x

    assert _sections(documented.__doc__) == {"Parameters", "Returns", "Raises"}
    assert _sections(bare.__doc__) == set()
    assert len(_public_callables()) > 40


def test_public_callables_document_parameters_returns_raises():
    problems = missing_sections()
    assert not problems, (
        f"{len(problems)} public callables lack NumPy docstring sections:\n  "
        + "\n  ".join(problems)
    )
