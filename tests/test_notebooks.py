"""The notebooks run, and their committed outputs are those of a fresh run.

The site shows the notebooks as committed (executed by `scripts/execute_notebooks.py`). Each
notebook is executed here afresh, headless (nbclient, a fresh `python3` kernel per notebook,
from `notebooks/`, the script's own `execute`), and compared with the committed one, cell by
cell: no error; the same kinds of output; the same printed text, and the same numbers to the
digits they are printed with (numbers of wall-clock time excepted: `1.79 s`, and every number of
`speed_vs_error`, which measures this machine's speed); a figure wherever the committed
notebook has one, and at least one per notebook. When a change to the library or a notebook
changes what a notebook shows, rerun the script and commit the notebooks.

No wall-clock limit is asserted (speed lives in benchmarks/); the per-cell timeout only ends a
hung kernel, generous for a machine under three times its load.
"""

from __future__ import annotations

import copy
import importlib.util
import math
import re
from pathlib import Path

import nbformat
import pytest

ROOT = Path(__file__).resolve().parents[1]
NOTEBOOKS = ROOT / "notebooks"
_spec = importlib.util.spec_from_file_location(
    "execute_notebooks", ROOT / "scripts" / "execute_notebooks.py"
)
execute_notebooks = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(execute_notebooks)

#: The notebooks this test runs (every one of them must work; none is skipped).
NAMES = [
    "own_solver",
    "collision_laws",
    "effective_specularity",
    "stress_ratio",
    "refit",
    "speed_vs_error",
    "couette",
    "riser",
]
#: Notebooks whose printed numbers are this machine's speed: only their text is compared.
TIMED = {"speed_vs_error"}
FIX = "outputs differ from a fresh run: run `python scripts/execute_notebooks.py {0}` and commit"

# one worker runs them all, beside the rest of the suite (`-n auto --dist loadgroup`)
pytestmark = pytest.mark.xdist_group("notebooks")

_NUMBER = re.compile(r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?")
#: A number of seconds (`built in 1.79 s`, `3.7 s,`): wall-clock time, not compared.
_SECONDS = re.compile(r"\s*s\b")


def _stdout(cell) -> str:
    """What the cell printed to stdout and the text of its results (stderr: compile notes)."""
    parts = []
    for out in cell.get("outputs", []):
        if out.output_type == "stream" and out.name == "stdout":
            parts.append(out.text)
        elif out.output_type in ("execute_result", "display_data"):
            text = out.get("data", {}).get("text/plain", "")
            # a figure's repr (`<Figure size 416x320 with 1 Axes>`) is compared with the figure
            parts.append("" if "image/png" in out.data else text)
    return "".join(parts)


def _unit(token: str) -> float:
    """One unit in the last digit a number is printed with (`0.1790` -> 1e-4, `3e+07` -> 1e7)."""
    mantissa, _, exponent = token.lower().partition("e")
    decimals = len(mantissa.partition(".")[2])
    return 10.0 ** (int(exponent or 0) - decimals)


def _split(text: str, timed: bool):
    """`text` as (its words with each number replaced by `#`, [(number, token), ...])."""
    numbers = []

    def keep(m: re.Match) -> str:
        if not timed and not _SECONDS.match(text, m.end()):
            numbers.append((float(m.group()), m.group()))
        return "#"

    words = _NUMBER.sub(keep, text)
    return " ".join(words.split()), numbers


def _same(a: tuple[float, str], b: tuple[float, str]) -> bool:
    (x, tx), (y, ty) = a, b
    if max(abs(x), abs(y)) < 1e-10:  # round-off residuals (`1.7e-14`): their size, not digits
        return True
    tol = max(1.01 * max(_unit(tx), _unit(ty)), 1e-6 * max(abs(x), abs(y)))
    return math.isclose(x, y, rel_tol=0, abs_tol=tol)


def differences(committed, fresh, timed: bool = False) -> list[str]:
    """Where two executions of one notebook differ in what a reader sees."""
    if len(committed.cells) != len(fresh.cells):
        return [f"{len(committed.cells)} cells committed, {len(fresh.cells)} run"]
    found = []
    for i, (c, f) in enumerate(zip(committed.cells, fresh.cells, strict=True)):
        if c.cell_type != "code":
            continue
        if c.source != f.source:
            found.append(f"cell {i}: the committed source is not the notebook's")
            continue
        kinds = [
            sorted(k for k in o.get("data", {}) if k == "image/png")
            for o in c.get("outputs", [])
            if o.output_type != "stream"
        ]
        fresh_kinds = [
            sorted(k for k in o.get("data", {}) if k == "image/png")
            for o in f.get("outputs", [])
            if o.output_type != "stream"
        ]
        if kinds != fresh_kinds:
            found.append(f"cell {i}: outputs {kinds} committed, {fresh_kinds} run")
        (cw, cn), (fw, fn) = _split(_stdout(c), timed), _split(_stdout(f), timed)
        if cw != fw:
            found.append(f"cell {i}: text\n  committed {cw[:300]!r}\n  run       {fw[:300]!r}")
        elif len(cn) != len(fn) or not all(map(_same, cn, fn)):
            bad = [(a[1], b[1]) for a, b in zip(cn, fn, strict=True) if not _same(a, b)]
            found.append(f"cell {i}: numbers (committed, run) {bad[:8]}")
    return found


#: What a notebook must not do, since users copy it: reach into the command line's helpers
#: (`jaxbc.apps`), into private names (`bench._fmt`, `jaxbc._src`), or set XLA's flags.
_PRIVATE = re.compile(r"jaxbc\.apps|from\s+jaxbc\s+import\s+[^\n]*\bapps\b|\._(?!_)\w|XLA_FLAGS")


def private_uses(nb) -> list[str]:
    """The code lines of `nb` that use `jaxbc.apps`, a private name or `XLA_FLAGS`."""
    return [
        f"cell {i}: {line.strip()}"
        for i, cell in enumerate(nb.cells)
        if cell.cell_type == "code"
        for line in cell.source.splitlines()
        if _PRIVATE.search(line)
    ]


@pytest.mark.parametrize("name", NAMES)
def test_notebook_uses_the_public_api_only(name):
    """No `jaxbc.apps`, no `._private` access, no `XLA_FLAGS`: the computation in public calls."""
    nb = nbformat.read(NOTEBOOKS / f"{name}.ipynb", as_version=4)
    assert not private_uses(nb), private_uses(nb)


def test_private_uses_sees_each_kind():
    """The scan itself: each forbidden use is found, public calls and dunders are not."""

    def nb(*lines):
        return nbformat.v4.new_notebook(cells=[nbformat.v4.new_code_cell("\n".join(lines))])

    for bad in (
        "from jaxbc.apps import figures",
        "from jaxbc import apps",
        "import jaxbc.apps.bench as bench",
        "print(bench._fmt(row))",
        "from jaxbc._src.domain import value_now",
        'os.environ["XLA_FLAGS"] = "--xla_backend_optimization_level=0"',
    ):
        assert private_uses(nb("import jaxbc", bad)) == [f"cell 0: {bad}"], bad
    good = nb("x = jaxbc.effective_specularity(r, k)", "name = type(x).__name__", "_, y = f(z)")
    assert private_uses(good) == []
    md = nbformat.v4.new_notebook(cells=[nbformat.v4.new_markdown_cell("`jaxbc.apps`")])
    assert private_uses(md) == []  # prose may name them


def test_every_notebook_is_listed():
    present = {p.stem for p in NOTEBOOKS.glob("*.ipynb")}
    assert present == set(NAMES)


@pytest.mark.parametrize("name", NAMES)
def test_notebook_runs_and_matches_its_committed_outputs(name):
    committed = nbformat.read(NOTEBOOKS / f"{name}.ipynb", as_version=4)
    fresh = execute_notebooks.execute(copy.deepcopy(committed))
    errors = [
        f"cell {i}: {o.ename}: {o.evalue}"
        for i, c in enumerate(fresh.cells)
        for o in c.get("outputs", [])
        if o.output_type == "error"
    ]
    assert not errors, errors
    outputs = [o for c in fresh.cells for o in c.get("outputs", [])]
    figures = sum("image/png" in o.get("data", {}) for o in outputs)
    assert figures >= 1, "figures did not render"
    found = differences(committed, fresh, timed=name in TIMED)
    assert not found, FIX.format(name) + "\n" + "\n".join(found)


def test_differences_sees_a_changed_number_and_a_missing_figure():
    """The comparison itself: a last-digit change passes, a real change or lost figure fails."""

    def nb(text, png=True):
        cell = nbformat.v4.new_code_cell("print(x)")
        cell.outputs = [nbformat.v4.new_output("stream", name="stdout", text=text)]
        if png:
            cell.outputs.append(
                nbformat.v4.new_output("display_data", data={"image/png": "", "text/plain": ""})
            )
        return nbformat.v4.new_notebook(cells=[cell])

    ref = nb("slip 0.1790 m/s, built in 1.79 s, err 1.7e-14\n")
    assert differences(ref, nb("slip 0.1791 m/s, built in 9.10 s, err 3.2e-15\n")) == []
    assert differences(ref, nb("slip 0.1800 m/s, built in 1.79 s, err 1.7e-14\n"))
    assert differences(ref, nb("slip 0.1790 m/s, built in 1.79 s, err 1.7e-14\n", png=False))
    assert differences(ref, nb("slip 0.1790 m/h, built in 1.79 s, err 1.7e-14\n"))
    # a notebook of timings: its text is compared, its numbers are not
    assert differences(ref, nb("slip 0.2 m/s, built in 1.79 s, err 1.7e-14\n"), timed=True) == []
