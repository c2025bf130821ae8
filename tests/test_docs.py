"""The documentation site builds with ``mkdocs build --strict``, offline, and documents the API.

Strict mode turns broken links, missing pages, unresolved cross-references and docstring
warnings into errors. The build runs with HTTP(S) proxies pointing at a closed port, so a
plugin that tried to fetch anything at build time would fail it (MathJax is only named in a
``<script>`` tag, fetched by the reader's browser). Needs the ``docs`` extra
(``pip install -e ".[docs]"``); it fails without it.
"""

from __future__ import annotations

import importlib
import inspect
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

from tests.public_api import PUBLIC_MODULES

ROOT = Path(__file__).resolve().parents[1]

for _mod in (
    "mkdocs",
    "material",
    "mkdocstrings",
    "mkdocstrings_handlers.python",
    "mkdocs_jupyter",
):
    try:
        importlib.import_module(_mod)
    except ImportError as e:  # a missing extra fails the run; it is never skipped
        raise ImportError(f"{e}: install the docs extra, pip install -e '.[docs]'") from e

# one build per run under ``-n auto --dist loadgroup`` (plain ``-n`` may build twice)
pytestmark = pytest.mark.xdist_group("docs")


@pytest.fixture(scope="module")
def site(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("site")
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    dead = "http://127.0.0.1:9"  # nothing listens: any fetch at build time fails the build
    env.update(HTTP_PROXY=dead, HTTPS_PROXY=dead, ALL_PROXY=dead, NO_PROXY="", no_proxy="")
    env.update(http_proxy=dead, https_proxy=dead, NO_MKDOCS_2_WARNING="1")
    cmd = [sys.executable, "-m", "mkdocs", "build", "--strict", "-f", ROOT / "mkdocs.yml"]
    p = subprocess.run(
        [str(c) for c in (*cmd, "-d", out)],
        cwd=ROOT,
        env=env,
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert p.returncode == 0, (
        f"mkdocs build --strict failed:\n{p.stdout[-3000:]}\n{p.stderr[-6000:]}"
    )
    return out


def test_site_builds(site):
    assert (site / "index.html").exists()
    for page in ("model", "methods", "wall_models", "export", "solvers", "sharding", "claims"):
        assert (site / page / "index.html").exists(), page
    assert not (ROOT / ".cache").exists() or not any((ROOT / ".cache").glob("mkdocs-jupyter/*"))


def test_notebooks_rendered(site):
    notebooks = sorted(p.stem for p in (ROOT / "notebooks").glob("*.ipynb"))
    assert notebooks
    for nb in notebooks:
        html = site / "notebooks" / nb / "index.html"
        assert html.exists(), f"notebooks/{nb}.ipynb is not rendered (add it to mkdocs.yml's nav)"
        assert "jp-Cell" in html.read_text(encoding="utf-8"), nb


def test_math_is_rendered_for_mathjax(site):
    html = (site / "index.html").read_text(encoding="utf-8")
    assert 'class="arithmatex"' in html
    assert "mathjax" in html.lower()


def _api_ids(site: Path) -> set[str]:
    ids: set[str] = set()
    for html in (site / "api").rglob("*.html"):
        ids |= set(re.findall(r'id="([^"]+)"', html.read_text(encoding="utf-8")))
    return ids


def test_every_public_name_is_in_the_api_reference(site):
    """Each name of each public module's ``__all__`` has its own entry in the API pages."""
    ids = _api_ids(site)
    missing = []
    documented_at: dict[int, str] = {}
    for name in PUBLIC_MODULES:
        mod = importlib.import_module(f"jaxbc.{name}")
        assert f"jaxbc.{name}" in ids, f"no API page for jaxbc.{name}"
        for attr in mod.__all__:
            if f"jaxbc.{name}.{attr}" in ids:
                documented_at[id(getattr(mod, attr))] = f"jaxbc.{name}.{attr}"
            else:
                missing.append(f"jaxbc.{name}.{attr}")
    import jaxbc

    for attr in jaxbc.__all__:
        obj = getattr(jaxbc, attr)
        if inspect.ismodule(obj):
            ok = obj.__name__ in ids  # its own page
        elif f"jaxbc.{attr}" in sys.modules:
            # jaxbc.specularity is both a module and (in the namespace) a function: the
            # generator sees the module, so the function counts where its module documents it.
            ok = id(obj) in documented_at
        else:
            ok = f"jaxbc.{attr}" in ids
        if not ok:
            missing.append(f"jaxbc.{attr}")
    assert not missing, "public names missing from the API reference: " + ", ".join(missing)


def test_getting_started_example_is_the_readmes():
    """docs/index.md shows the README's example verbatim (tests/test_readme.py runs that one)."""

    def first_python_block(path: Path) -> str:
        text = path.read_text(encoding="utf-8")
        return re.search(r"```python\n(.*?)```", text, re.S).group(1)

    assert first_python_block(ROOT / "docs" / "index.md") == first_python_block(ROOT / "README.md")
