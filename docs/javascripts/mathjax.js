// MathJax 3 configuration. MathJax itself is served by the site (javascripts/mathjax/, copied
// from the pinned django-static-mathjax package by docs/_ext/mathjax_local.py): no CDN.
//  - Markdown pages: pymdownx.arithmatex (generic mode) writes \( \) and \[ \] in elements of
//    class "arithmatex".
//  - Notebook pages: Jupyter Markdown cells write $ $ and $$ $$ (in headings too, which become
//    the page's header and table of contents).
// So the whole page is searched for maths, except code (MathJax skips <pre> and <code>) and
// the notebooks' code cells (their source and outputs). (An ignoreHtmlClass of ".*|" with
// processHtmlClass would also skip the children of the processed elements, such as a Markdown
// cell's <h1>.)
window.MathJax = {
  // macros beyond MathJax's default packages, loaded from the site (the autoloader's on-demand
  // load of \boldsymbol left it undefined, shown in red)
  loader: { load: ["[tex]/boldsymbol"] },
  tex: {
    packages: { "[+]": ["boldsymbol"] },
    inlineMath: [["\\(", "\\)"], ["$", "$"]],
    displayMath: [["\\[", "\\]"], ["$$", "$$"]],
    processEscapes: true,
    processEnvironments: true,
  },
  options: {
    ignoreHtmlClass: "jp-CodeCell|md-search|tex2jax_ignore",
    processHtmlClass: "arithmatex",
  },
};

document$.subscribe(() => {
  MathJax.startup.output.clearCache();
  MathJax.typesetClear();
  MathJax.texReset();
  MathJax.typesetPromise();
});
