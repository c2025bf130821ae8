"""Every accuracy figure the docs state, parsed from the doc's text, against what the code gives.

Each entry of `FIGURES` names a doc (a Markdown file, or the docstring of a public object the
API pages render), a pattern that finds one stated figure in it (exactly once: a rewritten
sentence fails here until its entry is updated) and the computation it states. A figure
stated with `d` significant digits passes when the computed value is within one unit of its
last digit (`6.9e-12` stands for [6.8e-12, 7.0e-12]); a stated bound (`REFERENCE_ERRORS`) must
equal the constant. The computations are the measurements the docs describe: the exact form
against the shipped 40-digit mpmath table (`jaxbc/data/rigid_planar_reference.json`), the
quadrature against the exact form on `python -m jaxbc bench`'s set (rigid planar) or the
shipped mpmath table of the other laws and kinematics (`jaxbc/data/law_reference.json`), and
wall models' certified errors for the wall `mu = 0.3`, `e_w = 0.9`. Speed figures are not
here: they come from `benchmarks/`, with the load they were measured at.
"""

from __future__ import annotations

import ast
import functools
import importlib
import inspect
import json
import math
import re
import types
from pathlib import Path

import jax
import numpy as np
import pytest

import jaxbc
from jaxbc._src.methods import wall_model as wm
from jaxbc.apps.bench import error_set, law_set
from jaxbc.exact import phi_prime_exact
from jaxbc.quadrature import phi_prime_quadrature
from tests.public_api import PUBLIC_MODULES

ROOT = Path(__file__).resolve().parents[1]
NUM = r"(\d(?:\.\d+)?e-\d+)"  # a figure as the docs write it: 6.9e-12, 2e-13


def _x64(fn):
    @functools.cache
    @functools.wraps(fn)
    def inner(*args):
        with jax.enable_x64(True):
            return float(fn(*args))

    return inner


@_x64
def exact_vs_mpmath():
    rows = json.loads((ROOT / "jaxbc" / "data" / "rigid_planar_reference.json").read_text())
    r, k, ref = (np.array([float(x[c]) for x in rows["rows"]]) for c in ("r", "k", "phi"))
    got = np.asarray(phi_prime_exact(r, k))
    keep = ref != 0  # k = 0: the exact zero, no relative error
    return np.max(np.abs(got[keep] / ref[keep] - 1))


@_x64
def quadrature_error(law, kinematics, nodes):
    if (law, kinematics) == ("rigid", "planar"):
        r, k = error_set()
        ref = np.asarray(phi_prime_exact(r, k))
    else:
        r, k, ref = law_set(law, kinematics)
    got = phi_prime_quadrature(r, k, law=law, kinematics=kinematics, nodes=nodes)
    return np.max(np.abs(np.asarray(got) / ref - 1))


def full_kinematics(nodes):
    return max(quadrature_error(law, "full", nodes) for law in ("rigid", "wu"))


@_x64
def certified(law, kinematics, rtol):
    cls = {"rigid": jaxbc.RigidBody, "wu": jaxbc.WuEtAl}[law]
    return jaxbc.wall_model(cls(0.3, 0.9), kinematics=kinematics, rtol=rtol).max_rel_error


def reference_bound(kind, kinematics):
    return wm.REFERENCE_ERRORS[(kind, kinematics)]


def _doc(name):
    if name.endswith(".md"):
        return (ROOT / name).read_text()
    obj = jaxbc
    for part in name.split(".")[1:]:
        obj = getattr(obj, part)
    return inspect.getdoc(obj)


_TABLE = r"`quadrature` \(24 nodes\) \|[^\n]*?"
_MODEL = r"`wall_model\(law, kinematics, rtol\)` \|[^\n]*?"
_README_TABLE = [  # the methods table, in the README and in docs/methods.md
    (r"`exact` \(closed form\) \|[^\n]*?\| " + NUM + r" \(vs mpmath\)", exact_vs_mpmath, ()),
    (_TABLE + "rigid planar " + NUM, quadrature_error, ("rigid", "planar", 24)),
    (_TABLE + "Wu planar " + NUM, quadrature_error, ("wu", "planar", 24)),
    (_TABLE + ", full " + NUM, full_kinematics, (24,)),
    (_MODEL + "certified " + NUM + r" \(rigid planar, rtol 1e-10\)", certified,
     ("rigid", "planar", 1e-10)),
    (_MODEL + NUM + r" \(1e-13\)", certified, ("rigid", "planar", 1e-13)),
    (_MODEL + NUM + r" \(Wu full, 1e-10\)", certified, ("wu", "full", 1e-10)),
]  # fmt: skip
FIGURES = [
    *[("README.md", *f) for f in _README_TABLE],
    *[("docs/methods.md", *f) for f in _README_TABLE],
    ("README.md", r"itself " + NUM + " from 40-digit mpmath", exact_vs_mpmath, ()),
    ("README.md", r"mpmath \(" + NUM + " exact", reference_bound, ("exact", "planar")),
    ("README.md", r"mpmath \(1e-15 exact, " + NUM + " Wu planar", reference_bound,
     ("known", "planar")),
    ("README.md", r"Wu planar, " + NUM + " full", reference_bound, ("known", "full")),
    ("docs/methods.md", r"20 nodes 1\.2e-9, 24 nodes " + NUM, quadrature_error,
     ("rigid", "planar", 24)),
    ("docs/methods.md", r"full kinematics: 24 nodes " + NUM, full_kinematics, (24,)),
    ("docs/methods.md", r"full kinematics: 24 nodes [^,]*, 32 nodes " + NUM, full_kinematics,
     (32,)),
    ("docs/wall_models.md", r"model\.max_rel_error +# the certified error, " + NUM, certified,
     ("wu", "full", 1e-10)),
    ("docs/wall_models.md", r"\| exact \(rigid, planar\) \| " + NUM, exact_vs_mpmath, ()),
    ("docs/wall_models.md", r"\| exact \(rigid, planar\) \| [^|]*\| " + NUM, reference_bound,
     ("exact", "planar")),
    ("docs/wall_models.md", r"\| quadrature, 24 nodes \(Wu, planar\) \| " + NUM,
     quadrature_error, ("wu", "planar", 24)),
    ("docs/wall_models.md", r"\| quadrature, 24 nodes \(Wu, planar\) \| [^|]*\| " + NUM,
     reference_bound, ("known", "planar")),
    ("docs/wall_models.md", r"\| quadrature, 32 nodes \(full kinematics\) \| " + NUM,
     full_kinematics, (32,)),
    ("docs/wall_models.md", r"\| quadrature, 32 nodes \(full kinematics\) \| [^|]*\| " + NUM,
     reference_bound, ("known", "full")),
    ("jaxbc.effective_specularity", r"default nodes " + NUM + r" \(rigid planar\)",
     quadrature_error, ("rigid", "planar", 24)),
    ("jaxbc.effective_specularity", NUM + r" \(Wu\s+planar\)", quadrature_error,
     ("wu", "planar", 24)),
    ("jaxbc.effective_specularity", NUM + r" \(full kinematics\)", full_kinematics, (24,)),
    ("jaxbc.methods.auto_method", r"default nodes " + NUM + " rigid planar", quadrature_error,
     ("rigid", "planar", 24)),
    ("jaxbc.methods.auto_method", NUM + r" Wu planar", quadrature_error, ("wu", "planar", 24)),
    ("jaxbc.methods.auto_method", NUM + r"\s+full", full_kinematics, (24,)),
]  # fmt: skip


def _within_last_digit(stated: str, value: float) -> bool:
    mantissa, exp = stated.split("e")
    digits = len(mantissa.replace(".", ""))
    unit = 10.0 ** (int(exp) - (digits - 1))
    return abs(value - float(stated)) <= unit * (1 + 1e-9)


@pytest.mark.parametrize(
    ("doc", "pattern", "compute", "args"),
    FIGURES,
    ids=[f"{d}:{c.__name__}{a}" for d, _, c, a in FIGURES],
)
def test_doc_figure_matches_the_code(doc, pattern, compute, args):
    found = re.findall(pattern, _doc(doc))
    assert len(found) == 1, f"{doc}: {pattern!r} found {len(found)} times (the text changed?)"
    stated = found[0]
    value = compute(*args)
    if compute is reference_bound:
        assert float(stated) == value, (doc, stated, value)
    else:
        assert math.isfinite(value)
        assert _within_last_digit(stated, value), (
            f"{doc} states {stated}; the code gives {value:.3g}"
        )


def test_public_constants_state_their_values():
    # the API pages show a constant's docstring, not its source expression (which may be code,
    # `("auto", *_ALIASES)`): each public constant has one, and a stated `Value:` is its value
    seen = 0
    for name in PUBLIC_MODULES:
        mod = getattr(jaxbc, name)
        homes = [
            importlib.import_module(m)
            for m in re.findall(r"^from (jaxbc\._src\.[\w.]+) import", inspect.getsource(mod), re.M)
        ]
        for attr in mod.__all__:
            v = getattr(mod, attr)
            if callable(v) or isinstance(v, types.ModuleType):
                continue
            seen += 1
            docs = [d for d in (_attribute_doc(h, attr) for h in homes) if d]
            assert len(docs) == 1, f"jaxbc.{name}.{attr}: no docstring where it is defined"
            stated = re.search(r"Value:\s*`(.*?)`\.|Value:\n\n(.*)", docs[0], re.S)
            if stated:
                text = stated.group(1) or inspect.cleandoc(stated.group(2))
                assert ast.literal_eval(text) == v, (name, attr)
    assert seen >= 10, seen


def _attribute_doc(mod, attr):
    """The docstring under `attr = ...` in `mod`'s source (what griffe shows), or `None`."""
    body = ast.parse(inspect.getsource(mod)).body
    for node, nxt in zip(body, body[1:], strict=False):
        target = node.targets[0] if isinstance(node, ast.Assign) else getattr(node, "target", None)
        if isinstance(target, ast.Name) and target.id == attr:
            if isinstance(nxt, ast.Expr) and isinstance(nxt.value, ast.Constant):
                return nxt.value.value
    return None
