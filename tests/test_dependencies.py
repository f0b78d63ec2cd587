"""No declared runtime dependency is unused: every distribution of pyproject.toml's ``[project]
dependencies`` is imported by some module of softjax/ (the import statements of every
softjax/**/*.py, read from its syntax tree), or stands in :data:`ALLOWED` with the softjax feature that
needs it; and the checker flags a dependency that nothing imports."""

from __future__ import annotations

import ast
import re
import shutil
from pathlib import Path

try:
    import tomllib
except ModuleNotFoundError:  # Python 3.10
    import tomli as tomllib

ROOT = Path(__file__).resolve().parents[1]
PYPROJECT = ROOT / "pyproject.toml"
PACKAGE = ROOT / "softjax"

IMPORT_NAMES: dict[str, str] = {}
"""Distribution name (normalised: lower case, ``-`` and ``.`` as ``_``) -> its import name, where they
differ (none of softjax's do today: jax, jaxopt, optax, numpy, matplotlib, scipy, tomli import under
their own names)."""

ALLOWED = {
    # softjax.core.cache: the persistent compilation cache is bounded (jax_compilation_cache_max_size),
    # and JAX then locks every cache entry with filelock, which JAX imports and does not declare
    "filelock": "softjax.core.cache (the bounded compilation cache: JAX's file lock on every entry)",
    # softjax.core.cache.Program: jax.export serialises the traced programs kept on disk with
    # flatbuffers, which JAX imports and does not declare
    "flatbuffers": "softjax.core.cache.Program (jax.export's serialisation of traced programs)",
}
"""Dependencies declared on JAX's behalf that no softjax module imports, each with the feature of
softjax that needs it (pyproject.toml's comments say the same)."""


def normalise(name: str) -> str:
    return re.sub(r"[-_.]+", "_", name).lower()


def declared(pyproject_text: str) -> list[str]:
    """The distribution names of ``[project] dependencies`` (normalised; versions, extras and
    environment markers dropped)."""
    deps = tomllib.loads(pyproject_text)["project"].get("dependencies", [])
    return [normalise(re.match(r"\s*([A-Za-z0-9][A-Za-z0-9._-]*)", d).group(1)) for d in deps]


def imports_of(path: Path) -> set[str]:
    """Top-level names of every absolute import statement of one file (normalised), wherever it stands
    (module level, inside a function, in a ``try`` fallback)."""
    names = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"), str(path))):
        if isinstance(node, ast.Import):
            names |= {normalise(a.name.split(".")[0]) for a in node.names}
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            names.add(normalise(node.module.split(".")[0]))
    return names


def imported(package: Path) -> set[str]:
    """:func:`imports_of` every ``package``/**/*.py."""
    return set().union(*(imports_of(p) for p in sorted(package.rglob("*.py"))))


def unused(pyproject_text: str, package: Path, allowed=ALLOWED) -> list[str]:
    """Declared runtime dependencies that no module of ``package`` imports and ``allowed`` does not
    name."""
    used = imported(package)
    return [d for d in declared(pyproject_text)
            if normalise(IMPORT_NAMES.get(d, d)) not in used and d not in allowed]


def test_every_runtime_dependency_is_imported():
    bad = unused(PYPROJECT.read_text(encoding="utf-8"), PACKAGE)
    assert not bad, (f"declared in pyproject.toml [project] dependencies but imported by no module of "
                     f"softjax/ (and not in ALLOWED with the feature that needs it): {bad}")


def test_allowed_entries_are_declared_and_not_imported():
    # an entry for a dependency no longer declared, or one softjax now imports itself, is stale
    deps = declared(PYPROJECT.read_text(encoding="utf-8"))
    used = imported(PACKAGE)
    assert set(ALLOWED) <= set(deps), sorted(set(ALLOWED) - set(deps))
    assert not set(ALLOWED) & used, sorted(set(ALLOWED) & used)
    text = PYPROJECT.read_text(encoding="utf-8")
    for name in ALLOWED:  # pyproject.toml says why, beside the declaration
        line = next(ln for ln in text.splitlines() if re.match(rf'\s*"{name}\b', ln))
        assert "#" in line, f"pyproject.toml declares {name} without a comment naming its use"


def test_the_checker_flags_an_extra_dependency():
    text = PYPROJECT.read_text(encoding="utf-8")
    extra = '    "leftpad-extra>=1.0; python_version >= \'3\'",  # a dependency nothing imports\n'
    fake = text.replace("dependencies = [\n", "dependencies = [\n" + extra, 1)
    assert fake != text
    assert unused(fake, PACKAGE) == ["leftpad_extra"]
    # the allow-list is what lets filelock and flatbuffers through
    assert sorted(unused(text, PACKAGE, allowed={})) == ["filelock", "flatbuffers"]


def test_the_checker_flags_a_dependency_whose_only_import_is_removed(tmp_path):
    # optax is imported by softjax.actuator.tolerance.stochastic alone: without that module it is unused
    copy = tmp_path / "softjax"
    shutil.copytree(PACKAGE, copy, ignore=shutil.ignore_patterns("__pycache__"))
    users = [p for p in sorted(copy.rglob("*.py")) if "optax" in imports_of(p)]
    assert [p.relative_to(copy).as_posix() for p in users] == ["actuator/tolerance/stochastic.py"]
    users[0].unlink()
    assert unused(PYPROJECT.read_text(encoding="utf-8"), copy) == ["optax"]

