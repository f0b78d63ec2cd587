"""Build (and optionally execute) the softjax notebooks from their percent-format sources.

Sources live in ``notebooks/src/NN_name.py``: cells start with ``# %%`` (code) or
``# %% [markdown]`` (Markdown, every line prefixed with ``# `` or ``#``). The first code cell of
every notebook gets ``%matplotlib inline`` prepended.

Usage (from the repository root)::

    python notebooks/_build.py                 # write every notebooks/NN_name.ipynb (no outputs)
    python notebooks/_build.py --execute       # ... and execute them, saving outputs and figures
    python notebooks/_build.py 01 --execute    # only notebooks whose name starts with "01"

Executed notebooks keep their outputs (figures included), so a reader sees them on GitHub.
Execution sets ``SOFTJAX_STATIC=1`` so interactive cells take their static (headless) path.
CI runs them with ``python -m pytest --nbmake notebooks/``.
"""

from __future__ import annotations

import argparse
import os
import pathlib
import sys
import time

import nbformat

HERE = pathlib.Path(__file__).resolve().parent
SRC = HERE / "src"


def parse(text: str) -> list:
    """Cells of a percent-format source: list of nbformat cells."""
    cells, kind, buf = [], None, []

    def flush():
        if kind is None:
            return
        body = "\n".join(buf).strip("\n")
        if not body:
            return
        if kind == "markdown":
            lines = [ln[2:] if ln.startswith("# ") else ln[1:] if ln.startswith("#") else ln
                     for ln in body.split("\n")]
            cells.append(nbformat.v4.new_markdown_cell("\n".join(lines)))
        else:
            cells.append(nbformat.v4.new_code_cell(body))

    for line in text.split("\n"):
        if line.startswith("# %%"):
            flush()
            kind, buf = ("markdown" if "[markdown]" in line else "code"), []
        elif kind is not None:
            buf.append(line)
    flush()
    return cells


def build(src: pathlib.Path) -> nbformat.NotebookNode:
    nb = nbformat.v4.new_notebook()
    nb.cells = parse(src.read_text())
    for c in nb.cells:
        if c.cell_type == "code":
            c.source = "%matplotlib inline\n" + c.source
            break
    nb.metadata["kernelspec"] = {"display_name": "Python 3", "language": "python", "name": "python3"}
    nb.metadata["language_info"] = {"name": "python"}
    return nb


def execute(nb, path: pathlib.Path, timeout: int = 900) -> float:
    from nbclient import NotebookClient

    os.environ["SOFTJAX_STATIC"] = "1"
    t0 = time.perf_counter()
    NotebookClient(nb, timeout=timeout, kernel_name="python3",
                   resources={"metadata": {"path": str(path.parent)}}).execute()
    return time.perf_counter() - t0


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("only", nargs="*", help="notebook name prefixes (default: all)")
    ap.add_argument("--execute", action="store_true", help="execute and save the outputs")
    args = ap.parse_args(argv)
    for src in sorted(SRC.glob("[0-9][0-9]_*.py")):
        if args.only and not any(src.stem.startswith(o) for o in args.only):
            continue
        nb = build(src)
        out = HERE / (src.stem + ".ipynb")
        if args.execute:
            dt = execute(nb, out)
            print(f"{out.name}: executed in {dt:.1f} s", flush=True)
        nbformat.validate(nb)
        nbformat.write(nb, out)
        print(f"wrote {out.relative_to(HERE.parent)}", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
