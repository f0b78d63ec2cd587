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
         "textile": ["--x", "10", "15", "4", "--y", "0", "100", "4"],
         "textile_twist": ["--x", "-10", "10", "3", "--y", "0", "100", "4"]}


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
    from softjax.cli.map import DEFAULT_AXES

    assert kinds == {*DEFAULT_AXES, "custom"}  # one line per map kind the command offers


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


# ----------------------------------------------------------------------- real outputs against their schemas
# every JSON file the commands above write, with its JSON Schema (docs/schemas/, draft 2020-12; the
# schemas themselves and their sync with docs/files.md are tested in tests/test_schemas.py)
OUTPUTS = [
    ("out/index_finger/recipe.json", "recipe.json"),
    ("out/index_grasp/recipe.json", "recipe.json"),
    ("out/thumb/recipe.json", "recipe.json"),  # twist targets
    ("out/index_finger_glove/recipe.json", "recipe.json"),
    ("out/pipe_crawler/recipe.json", "pipe_crawler_recipe.json"),
    ("out/crawl/gait.json", "gait.json"),
    ("out/index_tolerance/tolerance.json", "tolerance.json"),
    ("out/index_robust/recipe.json", "recipe.json"),  # with the tolerance and robust_comparison blocks
    ("out/glove/glove.json", "glove.json"),
    ("out/glove_source/glove.json", "glove.json"),
    ("out/targets/targets.json", "targets.json"),
    ("out/index_recorded/recipe.json", "recipe.json"),
]


@pytest.mark.parametrize("path, schema", OUTPUTS, ids=[p for p, _ in OUTPUTS])
def test_real_output_is_valid_against_its_schema(path, schema, outdir):
    """The file the README command wrote fits its schema (types, required keys, no unknown key), and
    copies of it with a required key missing, a number turned into a string or an unknown key added do
    not."""
    import json

    from test_schemas import BY_NAME, broken, errors

    f = outdir / path
    if not f.exists():
        pytest.fail(f"{f} was not written by the README commands above")
    doc = json.loads(f.read_text())
    assert BY_NAME[doc["schema"]] == schema
    problems = errors(doc, schema)
    assert not problems, f"{path} does not fit docs/schemas/{schema}:\n" + "\n".join(problems[:20])
    for what, bad in broken(doc, schema).items():
        assert errors(bad, schema), f"{path} with a {what} still fits docs/schemas/{schema}"


def test_every_json_output_is_validated(outdir):
    written = sorted(str(p.relative_to(outdir)) for p in outdir.rglob("*.json"))
    assert written and set(written) <= {p for p, _ in OUTPUTS}, written
