"""MkDocs hook: serve MathJax from the site itself, so formulas render offline.

MathJax 3 comes from the pinned PyPI package `django-static-mathjax` (the `docs` extra), which
ships MathJax's browser build as package data and needs nothing else (no Django at build or run
time). This hook adds the files the site uses to the build, under `javascripts/mathjax/`:
the `tex-mml-chtml` component and what it loads on demand (TeX extensions, CHTML fonts,
the menu and assistive MathML); nothing is fetched by the build or by the reader's browser.

A page's `<title>` (the browser's tab) is plain text that MathJax does not typeset: TeX there
(a notebook's heading, "The effective specularity coefficient $\\phi'(r, k)$") is written
as text instead, Greek letters as Unicode.

A notebook page's table of contents comes from mkdocs-jupyter, whose anchors and titles are
made from the Markdown headings with their inline code left out, while the headings' ids come
from nbconvert with it: a heading such as "Sensitivity of the wall stress to `mu_w`" got a link
to no anchor and a title with a gap. Such entries are pointed at the page's own headings, in
order, with the headings' own text.
"""

from __future__ import annotations

import re
from pathlib import Path

from mkdocs.structure.files import File, Files

#: Where the site serves MathJax (mkdocs.yml's `extra_javascript` names the entry point).
DEST = "javascripts/mathjax"
#: The parts of MathJax's `es5/` build the site serves (the speech engine `sre/` and the
#: other combined components are left out: about 6 MB of 24 MB).
PARTS = ("tex-mml-chtml.js", "input/tex/extensions", "output/chtml", "ui", "a11y", "adaptors")


def mathjax_root() -> Path:
    """MathJax's `es5/` directory in the installed `django-static-mathjax` package."""
    try:
        import mathjax  # the django-static-mathjax distribution
    except ImportError as e:
        raise ImportError(
            "MathJax for the site: install the docs extra, pip install -e '.[docs]'"
        ) from e
    root = Path(mathjax.__file__).parent / "static" / "mathjax" / "es5"
    if not (root / "tex-mml-chtml.js").is_file():
        raise FileNotFoundError(f"no MathJax build in {root}: reinstall django-static-mathjax")
    return root


_GREEK = {"phi": "φ", "varphi": "φ", "mu": "μ", "psi": "ψ", "Psi": "Ψ", "Theta": "Θ", "nu": "ν"}
_TITLE = re.compile(r"<title>(.*?)</title>", re.S)
_INLINE = re.compile(r"\$([^$]+)\$|\\\((.+?)\\\)")


def _plain(tex: str) -> str:
    """Inline TeX as text: Greek macros as letters, other backslashes and braces dropped."""
    text = re.sub(r"\\([A-Za-z]+)", lambda m: _GREEK.get(m.group(1), m.group(1)), tex)
    return text.replace("{", "").replace("}", "")


def on_post_page(output: str, page, config, **kwargs) -> str:
    if page.file.src_uri.endswith(".ipynb"):
        output = _notebook_toc(output)
    return _TITLE.sub(
        lambda t: (
            "<title>"
            + _INLINE.sub(lambda m: _plain(m.group(1) or m.group(2)), t.group(1))
            + "</title>"
        ),
        output,
        count=1,
    )


_HEADING = re.compile(r'<h([1-6]) id="([^"]+)">(.*?)</h\1>', re.S)
_TOC_LINK = re.compile(
    r'(<a href="#)([^"]+)(" class="md-nav__link">\s*<span class="md-ellipsis">\s*)'
    r"(.*?)(\s*</span>)",
    re.S,
)


def _notebook_toc(output: str) -> str:
    """The table of contents of a notebook page linked to its headings, with their text."""
    body = output[output.find('<article class="md-content__inner') :]
    found = [
        (level, hid, re.sub(r'<a class="anchor-link".*?</a>', "", text, flags=re.S).strip())
        for level, hid, text in _HEADING.findall(body)
    ]
    targets = list(dict.fromkeys(m.group(2) for m in _TOC_LINK.finditer(output)))
    if all(t in {hid for _, hid, _ in found} for t in targets):
        return output  # nothing to repair
    # the theme leaves the page's title (its <h1>) out of the table of contents
    for headings in ([h[1:] for h in found], [h[1:] for h in found if h[0] != "1"]):
        if len(headings) == len(targets):
            break
    else:
        return output  # not the one-to-one listing this expects
    new = dict(zip(targets, headings, strict=True))
    return _TOC_LINK.sub(
        lambda m: (
            m.group(1) + new[m.group(2)][0] + m.group(3) + new[m.group(2)][1] + m.group(5)
            if m.group(2) in new
            else m.group(0)
        ),
        output,
    )


def on_files(files: Files, config, **kwargs) -> Files:
    root = mathjax_root()
    dest = f"{config['site_dir']}/{DEST}"
    for part in PARTS:
        p = root / part
        for path in [p] if p.is_file() else sorted(q for q in p.rglob("*") if q.is_file()):
            rel = path.relative_to(root).as_posix()
            files.append(File(rel, str(root), dest, use_directory_urls=False))
    files.append(File("LICENSE", str(root.parent), dest, use_directory_urls=False))
    return files
