// MathJax 3 for the TeX in the pages: what pymdownx.arithmatex (generic mode) leaves in the Markdown
// pages, \( \) and \[ \] inside class "arithmatex", and the $ $ / $$ $$ of the notebooks' Markdown
// cells (class "jp-RenderedMarkdown", rendered by mkdocs-jupyter). Nothing else on a page is read as
// TeX. Typeset again after each page change of the Material theme.
window.MathJax = {
  tex: {
    inlineMath: [["\\(", "\\)"], ["$", "$"]],
    displayMath: [["\\[", "\\]"], ["$$", "$$"]],
    processEscapes: true,
    processEnvironments: true
  },
  options: {
    ignoreHtmlClass: ".*|",
    processHtmlClass: "arithmatex|jp-RenderedMarkdown"
  }
};

document$.subscribe(() => {
  MathJax.startup.output.clearCache()
  MathJax.typesetClear()
  MathJax.texReset()
  MathJax.typesetPromise()
})
