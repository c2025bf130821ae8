"""The documentation site builds with `mkdocs build --strict`, offline, and reads as it should.

Strict mode turns broken links, missing pages, unresolved cross-references and docstring
warnings into errors. The build runs with HTTP(S) proxies pointing at a closed port, so a
plugin that tried to fetch anything at build time would fail it. MathJax is served by the site
itself (docs/_ext/mathjax_local.py); a headless Chromium opens the built pages with no network
and checks that every formula was typeset (no raw TeX in the rendered text). The built HTML is
scanned for leftover reST/Markdown markup and private names. Needs the `docs` extra
(`pip install -e ".[docs]"`) and Debian's `chromium`; it fails without them.
"""

from __future__ import annotations

import html
import importlib
import inspect
import os
import re
import shutil
import subprocess
import sys
from html.parser import HTMLParser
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
    page = (site / "index.html").read_text(encoding="utf-8")
    assert 'class="arithmatex"' in page
    scripts = re.findall(r'<script[^>]*src="([^"]*)"', page)
    assert "javascripts/mathjax/tex-mml-chtml.js" in scripts, scripts
    assert not [s for s in scripts if re.match(r"(https?:)?//", s)], "a script from elsewhere"
    # served by the site itself, with the fonts and extensions MathJax loads on demand
    mj = site / "javascripts" / "mathjax"
    assert (mj / "tex-mml-chtml.js").stat().st_size > 500_000
    assert list((mj / "output" / "chtml" / "fonts" / "woff-v2").glob("*.woff"))
    assert (mj / "input" / "tex" / "extensions").is_dir()


def test_every_notebook_page_has_a_figure(site):
    """The notebooks are committed executed: each page shows its outputs, a figure at least."""
    for nb in sorted((ROOT / "notebooks").glob("*.ipynb")):
        page = (site / "notebooks" / nb.stem / "index.html").read_text(encoding="utf-8")
        assert len(re.findall(r"<img\b[^>]*src=\"data:image/png;base64,", page)) >= 1, (
            f"{nb.name}: no figure; run scripts/execute_notebooks.py and commit the notebooks"
        )
        assert "jp-OutputArea-output" in page, nb.name


class _Text(HTMLParser):
    """The text nodes of a page, each with the tags and classes of the elements around it."""

    VOID = {"area", "br", "col", "embed", "hr", "img", "input", "link", "meta", "source", "wbr"}

    def __init__(self) -> None:
        super().__init__(convert_charrefs=True)
        self.stack: list[tuple[str, list[str]]] = []
        self.nodes: list[tuple[str, set[str], set[str]]] = []

    def handle_starttag(self, tag, attrs):
        if tag not in self.VOID:
            self.stack.append((tag, (dict(attrs).get("class") or "").split()))

    def handle_endtag(self, tag):
        for i in range(len(self.stack) - 1, -1, -1):
            if self.stack[i][0] == tag:
                del self.stack[i:]
                break

    def handle_data(self, data):
        tags = {t for t, _ in self.stack}
        classes = {c for _, cs in self.stack for c in cs}
        self.nodes.append((data, tags, classes))


#: Leftover markup a reader must never see, anywhere outside code listings.
_MARKUP = {
    "reST double backticks": re.compile(r"``"),
    # a code span cut in two (wrapped onto a line read as a list item) leaves its backticks
    "an unmatched backtick": re.compile(r"`"),
    "an unresolved cross-reference": re.compile(r"\]\[[\w.]*\]"),
    "a Sphinx role": re.compile(r":(?:py:)?(?:func|class|mod|meth|attr|data|exc|obj|const|ref):`"),
    "raw TeX": re.compile(r"\\[(\[]|\$\$|\$[^$\s][^$]*\$|\\(?:varphi|phi|mathrm|frac|sqrt)\b"),
}
#: A private name (`_ALIASES`, `_pytree`): not `__init__`, not inside identifiers (`jax_enable`).
_PRIVATE = re.compile(r"(?:^|(?<=[\s(\[{,=*:]))_[A-Za-z][A-Za-z0-9]\w*(?<!__)\b")
#: Elements whose text MathJax typesets (mkdocs.yml, javascripts/mathjax.js), and code.
_MATH = {"arithmatex", "jp-RenderedMarkdown", "md-ellipsis", "md-nav__link"}
_CODE_CLASSES = {"jp-InputArea", "jp-OutputArea", "highlight", "jp-CodeCell"}


def _leftovers(site: Path) -> list[str]:
    found = []
    for page in sorted(site.rglob("*.html")):
        if page.relative_to(site).parts[0] in ("javascripts", "assets"):
            continue
        parser = _Text()
        parser.feed(page.read_text(encoding="utf-8"))
        api = page.relative_to(site).parts[0] == "api"
        for text, tags, classes in parser.nodes:
            if tags & {"script", "style"} or not text.strip():  # <title> too: the tab
                continue
            where = f"{page.relative_to(site)}: {html.escape(text.strip())[:120]!r}"
            listing = "pre" in tags or classes & _CODE_CLASSES
            if not listing:
                for what, pattern in _MARKUP.items():
                    if what == "raw TeX" and classes & _MATH:
                        continue
                    if pattern.search(text):
                        found.append(f"{what} in {where}")
            # private names: in the API reference's prose, signatures and values, not examples
            if api and not ({"doc-example", "language-pycon"} & classes) and _PRIVATE.search(text):
                if not ("pre" in tags and "doc-signature" not in classes):
                    found.append(f"a private name in {where}")
    return found


def test_no_leftover_markup_or_private_names(site):
    """No reST/Markdown markup, raw TeX outside maths, or `_private` name in the built pages."""
    found = _leftovers(site)
    assert not found, f"{len(found)} leftovers:\n" + "\n".join(found[:60])


def _chromium() -> str:
    for name in ("chromium", "chromium-browser", "google-chrome"):
        if path := shutil.which(name):
            return path
    raise FileNotFoundError("the browser test needs Chromium: apt-get install -y chromium")


#: Pages the browser opens: prose with inline and display maths, a notebook, an API page.
BROWSED = [
    "index.html",
    "model/index.html",
    "notebooks/effective_specularity/index.html",
    "api/boundary/index.html",
]


def _probe(site: Path, page: str, tmp: Path, script: str, window: str = "") -> str:
    """What `script` writes into the page's DOM once its scripts ran, from headless Chromium,
    offline: a copy of the page, next to it, runs `script` on load (it leaves its answer in
    `<pre id=out>`, which --dump-dom prints); no network at all."""
    src = site / page
    probe = src.with_name("_browser_probe.html")
    probe.write_text(
        src.read_text(encoding="utf-8").replace("</body>", f"<script>{script}</script></body>"),
        encoding="utf-8",
    )
    cmd = [
        _chromium(), "--headless", "--no-sandbox", "--disable-gpu",
        "--disable-background-networking", "--disable-component-update", "--disable-sync",
        "--no-first-run", f"--user-data-dir={tmp / 'profile'}",
        # no network: every host resolves nowhere, and no proxy is tried
        "--host-resolver-rules=MAP * ~NOTFOUND", "--no-proxy-server",
        "--allow-file-access-from-files", "--virtual-time-budget=20000", "--dump-dom",
        *([f"--window-size={window}"] if window else []),
        probe.as_uri(),
    ]  # fmt: skip
    try:
        p = subprocess.run(cmd, capture_output=True, text=True, timeout=180)
    finally:
        probe.unlink()
    assert p.returncode == 0, p.stderr[-3000:]
    out = re.search(r'<pre id="out">(.*?)</pre>', p.stdout, re.S)
    assert out, f"{page}: the page's scripts did not finish:\n{p.stderr[-2000:]}"
    return html.unescape(out.group(1))


def _rendered_text(site: Path, page: str, tmp: Path) -> str:
    """The text a reader sees once the page's scripts ran (MathJax typeset), code left out."""
    script = (
        "addEventListener('load', () => setTimeout(async () => {"
        "  await MathJax.startup.promise; await MathJax.typesetPromise();"
        # code listings are not maths: a notebook's plotting code has TeX in its labels
        "  document.querySelectorAll('pre, code').forEach(e => e.remove());"
        "  const t = document.body.innerText;"
        "  const n = document.querySelectorAll('mjx-container').length;"
        # a TeX error, or an undefined macro (MathJax writes its name in red)
        "  const e = document.querySelectorAll('mjx-merror, mjx-mtext[style*=red]').length;"
        "  document.documentElement.innerHTML = '<pre id=out></pre>';"
        "  document.getElementById('out').textContent ="
        "    'MJX ' + n + ' ERR ' + e + '\\n' + t;"
        "}, 500));"
    )
    return _probe(site, page, tmp, script)


def test_getting_started_code_fits_a_1280_px_window(site, tmp_path):
    """The code blocks of the first page need no scrolling at 1280 px (comments were cut off)."""
    script = (
        "addEventListener('load', () => setTimeout(() => {"
        "  const blocks = [...document.querySelectorAll('pre > code')];"
        "  const wide = blocks.filter(c => c.scrollWidth > c.clientWidth + 1).map(c =>"
        "    c.textContent.split('\\n').reduce((a, b) => (b.length > a.length ? b : a)));"
        "  document.documentElement.innerHTML = '<pre id=out></pre>';"
        "  document.getElementById('out').textContent ="
        "    'BLOCKS ' + blocks.length + '\\n' + wide.join('\\n');"
        "}, 500));"
    )
    head, _, wide = _probe(site, "index.html", tmp_path, script, window="1280,900").partition("\n")
    assert int(head.split()[1]) >= 4, head  # the page's code blocks were found
    assert not wide.strip(), f"code wider than its block at 1280 px (longest line of each):\n{wide}"


@pytest.mark.parametrize("page", BROWSED)
def test_formulas_render_offline_in_a_browser(site, page, tmp_path):
    """MathJax, served by the site, typesets every formula with no network: no raw TeX left."""
    text = _rendered_text(site, page, tmp_path)
    head, _, body = text.partition("\n")
    containers, errors = map(int, re.fullmatch(r"MJX (\d+) ERR (\d+)", head).groups())
    assert containers > 0, f"{page}: MathJax typeset nothing"
    assert errors == 0, f"{page}: {errors} formulas failed to typeset"
    raw = re.findall(r".{0,40}(?:\\\(|\\\[|\$[^$\s]|\\(?:varphi|phi|frac|mathrm)\b).{0,40}", body)
    assert not raw, f"{page}: raw TeX in the rendered text: {raw[:10]}"


def test_every_table_of_contents_entry_has_its_heading(site):
    """Each page's table-of-contents links point at a heading of that page."""
    broken = []
    for page in sorted(site.rglob("index.html")):
        text = page.read_text(encoding="utf-8")
        ids = set(re.findall(r'\bid="([^"]+)"', text))
        for target in re.findall(r'<a href="#([^"]+)" class="md-nav__link">', text):
            if target not in ids:
                broken.append(f"{page.relative_to(site)}#{target}")
    assert not broken, broken


def test_api_index_lists_jaxbc_once(site):
    """The page's table of contents names the `jaxbc` namespace once (it was listed twice)."""
    page = (site / "api" / "index.html").read_text(encoding="utf-8")
    start = page.index('<nav class="md-nav md-nav--secondary"')
    depth, end = 0, start
    for tag in re.finditer(r"<(/?)nav\b", page[start:]):
        depth += -1 if tag.group(1) else 1
        if depth == 0:
            end = start + tag.end()
            break
    entries = re.findall(
        r'<a href="(#[^"]*)" class="md-nav__link">\s*<span class="md-ellipsis">\s*jaxbc\s*<',
        page[start:end],
    )
    assert len(entries) == 1, entries


def _api_ids(site: Path) -> set[str]:
    ids: set[str] = set()
    for page in (site / "api").rglob("*.html"):
        ids |= set(re.findall(r'id="([^"]+)"', page.read_text(encoding="utf-8")))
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
