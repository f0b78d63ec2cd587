"""The layering of docs/development.md ("Layout") is an import-linter contract ([tool.importlinter] in
pyproject.toml), checked here, in the test command: the layers, a model's internals used only inside the
model, and jaxopt reached through softjax.core.optim only. Every import counts, also one written inside
a function. A copy of the package with one deliberately wrong import shows the check bites."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
LINT = Path(sys.executable).with_name("lint-imports")

pytestmark = pytest.mark.skipif(not LINT.exists(), reason="import-linter not installed (the dev extra)")


def _lint(cwd: Path, pythonpath: Path) -> subprocess.CompletedProcess:
    env = {**os.environ, "PYTHONPATH": str(pythonpath)}
    return subprocess.run([str(LINT), "--no-cache", "--config", str(cwd / "pyproject.toml")], cwd=cwd,
                          env=env, capture_output=True, text=True, timeout=120)


def test_the_layering_contracts_are_kept():
    res = _lint(ROOT, ROOT)
    assert res.returncode == 0, res.stdout + res.stderr
    assert "3 kept, 0 broken" in res.stdout, res.stdout


@pytest.mark.parametrize("module,wrong,broken", [
    ("core/units.py", "from softjax.actuator import run", "softjax.core.units -> softjax.actuator.run"),
    ("tube/__init__.py", "from softjax import textile", "softjax.tube -> softjax.textile"),
    ("maps/standard.py", "from softjax.tube import model", "softjax.maps.standard -> softjax.tube.model"),
    ("actuator/chain.py", "import jaxopt", "softjax.actuator.chain -> jaxopt"),
    ("actuator/run.py", "from softjax.plots import recipe",
     "softjax.actuator.run -> softjax.plots.recipe"),
    ("crawler/plan.py", "from softjax.reports import crawler",
     "softjax.crawler.plan -> softjax.reports.crawler"),
    ("reports/recipe.py", "from softjax.plots import recipe",
     "softjax.reports.recipe -> softjax.plots.recipe"),
], ids=["core-imports-actuator", "model-imports-model", "maps-reaches-into-tube", "jaxopt-outside-optim",
        "numerics-draws-a-figure", "numerics-builds-a-document", "document-draws-a-figure"])
def test_a_deliberately_wrong_import_breaks_a_contract(tmp_path, module, wrong, broken):
    shutil.copytree(ROOT / "softjax", tmp_path / "softjax", ignore=shutil.ignore_patterns("__pycache__"))
    shutil.copy(ROOT / "pyproject.toml", tmp_path / "pyproject.toml")
    target = tmp_path / "softjax" / module
    # inside a function, where a hand-written check of the module's top-level imports would miss it
    target.write_text(target.read_text() + f"\n\ndef _wrong():\n    {wrong}  # deliberately wrong\n")
    res = _lint(tmp_path, tmp_path)
    assert res.returncode != 0, res.stdout
    assert "BROKEN" in res.stdout and broken in res.stdout, res.stdout
