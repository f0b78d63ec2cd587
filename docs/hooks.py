"""Build code of the documentation site (mkdocs.yml names this file twice); not a page.

* MkDocs hook ``on_files``: adds ``notebooks/*.ipynb`` (which live outside ``docs/``, next to their
  sources) to the site as ``notebooks/NAME/``, for mkdocs-jupyter to render. It runs before
  mkdocs-jupyter's own ``on_files``, which takes them for pages. ``on_page_content`` opens each
  notebook's page with a link to download it.
* Griffe extension :class:`SoftjaxDocs` (``extensions:`` of mkdocstrings' python handler), for the
  API pages:

  - the docstrings are numpydoc with reST inline markup, which the pages read as Markdown. Each
    ``:func:`name``` (``:mod:``, ``:class:``, ``:meth:``, ``:attr:``, ``:data:``; ``~`` shows the last
    component, a leading ``.`` is a suffix, as in Sphinx) becomes a link to that object where an API
    page documents it and plain code where none does (in a reST literal block and in a section
    item's type, which are shown as code: the name only);
    a paragraph ending in ``::`` (a literal block follows) ends in ``:``;
  - a function wrapped by reassignment, ``solve = jit_with_options(solve, Options)`` (the wrapper
    keeps the signature, ``functools.wraps``), is documented as the function, with its signature
    and defaults, not as a module attribute;
  - a module constant whose value is longer than ``LONG_VALUE`` characters (a table of lambdas) is
    shown without it;
  - a docstring type with a comma or a space (``array, shape (m,)``, ``float or array``) is shown as
    written; griffe would read it as a Python expression and print ``(array, shape(m))``;
  - names documented together (``Ri, wall, fibre_layer : float``) each show their own default
    (griffe shows the first one's for all).
"""

from __future__ import annotations

import re
from pathlib import Path

import griffe
from mkdocs.plugins import event_priority
from mkdocs.structure.files import File

ROOT = Path(__file__).resolve().parents[1]
NOTEBOOKS = ROOT / "notebooks"


@event_priority(100)  # before mkdocs-jupyter's on_files (priority 0), which turns them into pages
def on_files(files, config):
    for nb in sorted(NOTEBOOKS.glob("[!_]*.ipynb")):
        files.append(File(f"notebooks/{nb.name}", src_dir=str(ROOT), dest_dir=config["site_dir"],
                          use_directory_urls=config["use_directory_urls"]))
    return files


# what pymdownx.arithmatex makes of display math written inside a line, "... :\n  $$W = ...$$" (as in a
# list item): inline math between two stray dollars
INLINE_DISPLAY = re.compile(r'\$<span class="arithmatex">\\\(((?:(?!</span>).)*?)\\\)</span>\$', re.S)


def on_page_content(html, page, config, files):
    """``$$...$$`` inside a line becomes display math (MathJax), as written. A notebook's page opens
    with a link to the notebook itself (copied beside the page by mkdocs-jupyter's include_source) and
    to the source it is generated from."""
    html = INLINE_DISPLAY.sub(lambda m: f'<span class="arithmatex">\\[{m.group(1)}\\]</span>', html)
    name = page.file.src_uri
    if not (name.startswith("notebooks/") and name.endswith(".ipynb")):
        return html
    nb = name.rsplit("/", 1)[-1]
    link = (f'\n<p class="softjax-notebook"><a href="{nb}" download>Download {nb}</a> (generated from '
            f"<code>notebooks/src/{nb[:-6]}.py</code>; shown with the outputs saved in it, not executed "
            "here)</p>\n")
    head, h1, rest = html.partition("</h1>")  # under the notebook's title, where it has one
    return head + h1 + link + rest if h1 else link + html


ROLE = re.compile(r":(?:py:)?(func|mod|class|meth|attr|data|obj|exc|const):`([^`<>]+)`")
LITERAL = re.compile(r"(?<=\S)::[ \t]*$", re.M)
UNDERLINE = re.compile(r"^-{3,}\s*$")  # under a numpydoc section's title
ITEM_SECTIONS = {"Parameters", "Other Parameters", "Returns", "Yields", "Receives", "Raises", "Warns",
                 "Attributes", "Methods"}
LONG_VALUE = 100  # characters


def _patch_numpy_parser() -> None:
    """Two corrections to griffe's numpydoc parser (it has no options for them), applied where this
    griffe has the functions expected, else nothing: a docstring type with a comma or a space stays
    text (see the module docstring); and names documented together (``Ri, wall : float``) each get
    their own default from the signature (griffe gives every name of the group the first one's)."""
    try:
        from griffe._internal.docstrings import numpy as numpydoc
    except ImportError:
        return
    parse = getattr(numpydoc, "parse_docstring_annotation", None)
    read = getattr(numpydoc, "_read_parameters", None)
    if parse is None or read is None or getattr(read, "softjax", False):
        return

    def parse_annotation(annotation, docstring, *args, **kwargs):
        if isinstance(annotation, str) and re.search(r"[,\s]", annotation.strip()):
            return annotation
        return parse(annotation, docstring, *args, **kwargs)

    def read_parameters(lines, docstring, *args, **kwargs):
        params, offset = read(lines, docstring, *args, **kwargs)
        signature = getattr(docstring.parent, "parameters", None)
        for i, p in enumerate(params):
            grouped = any(0 <= j < len(params) and params[j].description is p.description
                          for j in (i - 1, i + 1))
            if grouped and signature is not None and p.name in signature:
                p.value = signature[p.name].default
        return params, offset

    read_parameters.softjax = True
    numpydoc.parse_docstring_annotation = parse_annotation
    numpydoc._read_parameters = read_parameters


class SoftjaxDocs(griffe.Extension):
    """What the API pages need from the docstrings and the source (see the module docstring)."""

    def __init__(self) -> None:
        super().__init__()
        self._functions: dict[str, griffe.Function] = {}
        _patch_numpy_parser()

    def on_function_instance(self, *, func: griffe.Function, **kwargs) -> None:
        self._functions[func.path] = func  # before `f = wrapper(f, ...)` replaces it in its module

    def on_package(self, *, pkg: griffe.Module, **kwargs) -> None:
        paths = {pkg.path}
        todo: list[griffe.Object] = []

        def walk(obj: griffe.Object) -> None:
            if obj.docstring is not None:
                todo.append(obj)
            for name, member in list(obj.members.items()):
                if member.is_alias:
                    continue
                if member.is_attribute:
                    member = self._unwrap(obj, name, member)
                if member.is_attribute and member.value is not None and len(str(member.value)) > LONG_VALUE:
                    member.value = None
                paths.add(member.path)
                walk(member)

        walk(pkg)
        for obj in todo:
            # literal: indentation of the line that opened a reST literal block; items: in a section
            # of items (Parameters, Returns, ...), whose "name : type" lines are shown as code
            out, literal, items = [], None, False
            for line in obj.docstring.value.split("\n"):
                indent = len(line) - len(line.lstrip())
                if literal is not None and line.strip() and indent <= literal:
                    literal = None
                if UNDERLINE.match(line) and out:
                    items = out[-1].strip() in ITEM_SECTIONS
                # code (a literal block, an item's type): the role's name only, no markup
                item = items and indent == 0 and line.strip() and not UNDERLINE.match(line)
                if literal is not None or item:
                    out.append(ROLE.sub(lambda m: m.group(2).lstrip("~"), line))
                    continue
                out.append(ROLE.sub(lambda m, o=obj: self._link(o, m.group(2), paths), line))
                if LITERAL.search(line):
                    literal = indent
            obj.docstring.value = LITERAL.sub(":", "\n".join(out))

    def _unwrap(self, parent: griffe.Object, name: str, attr: griffe.Attribute):
        """``solve = jit_with_options(solve, Options)``: the function it wraps, else ``attr``."""
        value = attr.value
        func = self._functions.get(attr.path)
        if (func is None or func.parent is not parent or not isinstance(value, griffe.ExprCall)
                or not value.arguments or str(value.arguments[0]) != name):
            return attr
        parent.set_member(name, func)
        if func.docstring is not None:
            func.docstring.parent = func  # griffe handed it to the attribute: defaults come from here
        return func

    @staticmethod
    def _resolve(obj: griffe.Object, name: str, paths: set[str]) -> str | None:
        if name.startswith("."):  # Sphinx: a suffix; the candidate nearest the docstring wins
            hits = [p for p in paths if p.endswith(name)]
            if not hits:
                return None
            return max(hits, key=lambda p: (len(_common_prefix(p, obj.path)), -len(p)))
        scope = obj if (obj.is_module or obj.is_class) else obj.parent
        head = name.split(".")[0]
        while scope is not None:  # the name in this scope, then in the scopes around it
            if f"{scope.path}.{name}" in paths:
                return f"{scope.path}.{name}"
            member = scope.members.get(head)
            if member is not None and member.is_alias:  # imported there
                return member.target_path + name[len(head):]
            scope = scope.parent
        if name in paths:
            return name
        hits = [p for p in paths if p.endswith("." + name)]  # a unique object of that name
        return hits[0] if len(hits) == 1 else name

    def _link(self, obj: griffe.Object, target: str, paths: set[str]) -> str:
        target = target.strip()
        short = target.startswith("~")
        target = target.lstrip("~")
        shown = target.rsplit(".", 1)[-1] if short else target.lstrip(".")
        ident = self._resolve(obj, target, paths) or target.lstrip(".")
        # "optional": an object that no API page documents is shown as code, without a warning
        return f'<autoref identifier="{ident}" optional><code>{shown}</code></autoref>'


def _common_prefix(a: str, b: str) -> str:
    out = []
    for x, y in zip(a.split("."), b.split(".")):
        if x != y:
            break
        out.append(x)
    return ".".join(out)
