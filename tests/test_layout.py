"""The layout is the pipeline: which package may import which, and no reaching into model internals.

Every ``softjax`` module is parsed (no import needed) and each of its imports resolved to an absolute
module name. Rules (the README's "Layout" section):

* ``softjax.core`` imports nothing of softjax but ``softjax.core``;
* ``softjax.materials`` imports only ``core`` and itself;
* a model package (``tube``, ``bending``, ``textile``) imports only ``core``, ``materials`` and itself;
* nothing outside a model package imports that package's internals (``softjax.tube.model``,
  ``from softjax.tube import model``, ...): only the package's public names;
* nothing but ``softjax.cli`` imports ``softjax.cli`` (and ``softjax.__main__``, which is only
  ``python -m softjax`` calling it).
"""

from __future__ import annotations

import ast
import pathlib

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[1] / "softjax"
MODELS = ("tube", "bending", "textile")
ALLOWED = {
    "core": {"core"},
    "materials": {"core", "materials"},
    **{m: {"core", "materials", m} for m in MODELS},
}


def _module_name(path: pathlib.Path) -> str:
    rel = path.relative_to(ROOT.parent).with_suffix("")
    parts = list(rel.parts)
    if parts[-1] == "__init__":
        parts = parts[:-1]
    return ".".join(parts)


def _imports(path: pathlib.Path):
    """(imported module, imported names or None) for every import in the file, absolute."""
    mod = _module_name(path)
    pkg = mod if path.name == "__init__.py" else mod.rpartition(".")[0]
    out = []
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            out += [(a.name, None) for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = pkg.split(".")
                base = base[: len(base) - (node.level - 1)]
                name = ".".join(base + ([node.module] if node.module else []))
            else:
                name = node.module or ""
            out.append((name, [a.name for a in node.names]))
    return out


FILES = sorted(ROOT.rglob("*.py"))


def _sub(name: str) -> str | None:
    """First-level subpackage of softjax that ``name`` belongs to ('' for softjax itself)."""
    if name == "softjax":
        return ""
    if not name.startswith("softjax."):
        return None
    return name.split(".")[1]


def test_every_module_parses_and_is_found():
    assert len(FILES) > 40
    assert any(f.name == "contract.py" for f in FILES)


@pytest.mark.parametrize("path", FILES, ids=lambda p: str(p.relative_to(ROOT)))
def test_imports_respect_the_layers(path):
    mod = _module_name(path)
    here = _sub(mod)
    for name, names in _imports(path):
        there = _sub(name)
        if there is None:
            continue
        targets = {there}
        if there == "" and names:  # "from softjax import tube, units"
            targets = {n for n in names if (ROOT / n).is_dir() or (ROOT / f"{n}.py").exists()}
        for t in targets:
            if t == "_config":
                continue
            if here in ALLOWED:
                assert t in ALLOWED[here], f"{mod} (layer {here!r}) imports {name} {names or ''}"
            if t == "cli":
                assert here == "cli" or mod == "softjax.__main__", f"{mod} imports the command line ({name})"


@pytest.mark.parametrize("path", FILES, ids=lambda p: str(p.relative_to(ROOT)))
def test_no_module_outside_a_model_imports_its_internals(path):
    mod = _module_name(path)
    here = _sub(mod)
    for name, names in _imports(path):
        for m in MODELS:
            if here == m:
                continue
            internal = name.startswith(f"softjax.{m}.")
            if name == f"softjax.{m}" and names:
                internal |= any((ROOT / m / f"{n}.py").exists() for n in names)
            assert not internal, f"{mod} reaches into softjax.{m} internals: {name} {names or ''}"


def test_the_checker_catches_a_violation(tmp_path):
    """The rule itself: a synthetic module outside the tube importing softjax.tube.model is caught."""
    fake_root = tmp_path / "softjax"
    (fake_root / "maps").mkdir(parents=True)
    (fake_root / "tube").mkdir()
    (fake_root / "tube" / "model.py").write_text("")
    bad = fake_root / "maps" / "bad.py"
    bad.write_text("from softjax.tube.model import radii\nfrom softjax.tube import model\n")
    global ROOT
    old, ROOT = ROOT, fake_root
    try:
        with pytest.raises(AssertionError, match="internals"):
            test_no_module_outside_a_model_imports_its_internals(bad)
    finally:
        ROOT = old


def test_package_init_is_small():
    n = len((ROOT / "__init__.py").read_text().splitlines())
    assert n <= 60, f"softjax/__init__.py has {n} lines"


@pytest.mark.parametrize("path", FILES, ids=lambda p: str(p.relative_to(ROOT)))
def test_no_module_imports_another_modules_private_names(path):
    """``from softjax.x.y import _name`` only from the module itself (``_config`` and dunders aside):
    a name used across modules is public, documented and kept."""
    mod = _module_name(path)
    for name, names in _imports(path):
        if _sub(name) is None or name == mod or not names:
            continue
        private = [n for n in names if n.startswith("_") and not n.startswith("__") and n != "_config"]
        assert not private, f"{mod} imports private names {private} from {name}"


def test_the_private_name_rule_catches_a_violation(tmp_path):
    fake_root = tmp_path / "softjax"
    (fake_root / "design").mkdir(parents=True)
    bad = fake_root / "design" / "bad.py"
    bad.write_text("from softjax.actuator.optimise import _res_and_jac\n")
    global ROOT
    old, ROOT = ROOT, fake_root
    try:
        with pytest.raises(AssertionError, match="private names"):
            test_no_module_imports_another_modules_private_names(bad)
    finally:
        ROOT = old
