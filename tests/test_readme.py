"""The README's command block works when pasted: every line runs (with short options) and writes its outputs.

The block under "## Command line" is parsed as the user would paste it; each ``.venv/bin/softjax ...``
line runs in this process (``softjax.cli.main``, the same entry point) from the repository root, with
``out/...`` redirected to a temporary folder and options that shorten it (small map grids, one design
start and two iterations, no figures). A command may exit 0, or 1 only where the shortening stops an
optimiser early (design); the folder it names must then hold its outputs.
"""

from __future__ import annotations

import os
import re
import shlex
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
README = ROOT / "README.md"
FILES_DOC = ROOT / "docs" / "files.md"  # the documentation site's page of file formats


def _block(heading: str) -> list[str]:
    text = README.read_text(encoding="utf-8")
    section = text[text.index(heading):]
    m = re.search(r"```bash\n(.*?)```", section, re.S)
    assert m, f"no bash block under {heading}"
    lines, cur = [], ""
    for raw in m.group(1).splitlines():
        cur += raw.rstrip()
        if cur.endswith("\\"):
            cur = cur[:-1] + " "
            continue
        if cur.strip():
            lines.append(cur.strip())
        cur = ""
    return lines


COMMANDS = _block("## Command line")

SMALL = {"extension": ["--x", "0", "90", "4", "--y", "0", "40", "4"],
         "twist": ["--x", "0", "90", "4", "--y", "0", "40", "4"],
         "bending": ["--x", "2", "20", "4", "--y", "0", "60", "4"],
         "textile": ["--x", "10", "15", "4", "--y", "0", "100", "4"]}


def _shorten(argv: list[str]) -> tuple[list[str], set[int]]:
    cmd = argv[0]
    ok = {0}
    if cmd == "design":
        argv += ["--starts", "1", "--max-iter", "2", "--no-plots", "--quiet"]
        ok = {0, 1}
    elif cmd in ("glove", "targets"):
        argv += ["--no-plots"]
    elif cmd == "crawl":
        argv += ["--no-plots", "--quiet"]
    elif cmd == "tolerance":
        argv += ["--samples", "50", "--no-plots", "--quiet"]
    elif cmd == "map":
        kind = argv[1]
        if kind in SMALL:
            argv += SMALL[kind]
        if "--x" in argv:  # a grid given on the line: keep its range, 4 points
            i = argv.index("--x")
            argv[i + 3] = "4"
        if "--y" not in argv:
            argv += ["--y", "0", "20", "4"]
        argv += ["--quiet"]
    return argv, ok


def test_the_block_is_complete_and_pasteable():
    assert len(COMMANDS) >= 10
    for line in COMMANDS:
        words = shlex.split(line, comments=True)
        assert words[0] == ".venv/bin/softjax", f"not a pasteable command: {line}"
    kinds = {shlex.split(c, comments=True)[2] for c in COMMANDS if shlex.split(c, comments=True)[1] == "map"}
    assert kinds == {"extension", "twist", "bending", "textile", "custom"}  # one line per map kind


@pytest.fixture(scope="module")
def outdir(tmp_path_factory):
    return tmp_path_factory.mktemp("readme")


IDS = [" ".join(shlex.split(c, comments=True)[1:3]) for c in COMMANDS]


@pytest.mark.parametrize("line", COMMANDS, ids=IDS)
def test_readme_command_runs(line, outdir, monkeypatch):
    from softjax.cli import main

    words = shlex.split(line, comments=True)[1:]
    words = [str(outdir / w) if w.startswith("out/") else w for w in words]
    argv, ok = _shorten(words)
    monkeypatch.chdir(ROOT)
    monkeypatch.setenv("MPLBACKEND", "Agg")
    rc = main(argv)
    assert rc in ok, f"{line} -> exit {rc}"
    out = Path(argv[argv.index("--out") + 1])
    assert out.is_dir() and any(out.iterdir()), f"{line}: nothing written to {out}"
    assert not any(p.name.startswith(".") for p in out.iterdir()), os.listdir(out)


# ------------------------------------------------------------------------- schemas against real outputs
def _section(start: str, end: str) -> str:
    text = FILES_DOC.read_text(encoding="utf-8")
    a = text.index(start)
    return text[a:text.index(end, a)]


def _documented(section: str) -> set[str]:
    """Every identifier inside the section's inline code spans (`name`, `{a, b, c}`, `x: [lo, hi]`)."""
    prose = re.sub(r"```.*?```", "", section, flags=re.S)  # fenced examples are not the schema
    spans = re.findall(r"`([^`]+)`", prose)
    groups = re.findall(r"[\[{]([^\]}`]*)[\]}]", prose)  # field lists written as {a, b} or [{a, b}]
    return {w for span in spans + groups for w in re.findall(r"[A-Za-z_][A-Za-z0-9_]*", span)}


def _keys(obj, depth=2) -> set[str]:
    """Keys of a JSON object and of the objects (or first elements of lists of objects) below it."""
    out = set()
    if isinstance(obj, dict):
        for k, v in obj.items():
            out.add(k)
            if depth > 0:
                out |= _keys(v, depth - 1)
    elif isinstance(obj, list) and obj and isinstance(obj[0], dict):
        out |= _keys(obj[0], depth)
    return out


SCHEMAS = [
    # (output file under the command's --out, docs/files.md section start, section end, keys not named)
    ("out/index_finger/recipe.json", "## `recipe.json`", "## `layouts.csv`", set()),
    # tip_closure_mm is keyed by the names of the segments the glove file's fingers get
    ("out/glove/glove.json", "## `glove.json`", "## `targets.toml`", {"s1", "s2", "s3", "s4", "s5"}),
    ("out/targets/targets.json", "## `targets.toml`", "## Map outputs", set()),
]


@pytest.mark.parametrize("path, start, end, exempt", SCHEMAS, ids=[s[0] for s in SCHEMAS])
def test_readme_schema_matches_a_real_output(path, start, end, exempt, outdir):
    """Every key the command writes (two levels deep) is documented in its section of the documentation
    site's file-format page (docs/files.md), and every top-level key the section lists as a bullet
    exists in the file."""
    import json

    f = outdir / path
    if not f.exists():
        pytest.fail(f"{f} was not written by the README commands above")
    data = json.loads(f.read_text())
    section = _section(start, end)
    missing = sorted(_keys(data) - _documented(section) - exempt)
    assert not missing, f"{path}: keys written but not documented in docs/files.md: {missing}"
    bullets = set(re.findall(r"^- `([A-Za-z_][A-Za-z0-9_]*)`", section, re.M))
    extra = sorted(bullets - set(data))
    assert not extra, f"docs/files.md lists keys {extra} not in {path}"
