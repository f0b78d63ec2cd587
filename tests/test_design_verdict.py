"""A design is done when every error is within the precision that matters ([objective]
tolerance_link_mm / tolerance_bend_deg, by default the recipe's fabrication rounding), whatever the
optimiser's own stopping tests said; the RESULT line gives that verdict first and the optimiser's outcome
beside it, and the exit code follows the verdict."""

from __future__ import annotations

import contextlib
import io
import json
import math
from pathlib import Path

import pytest

from softjax.actuator.verdict import result_line, verdict

ROOT = Path(__file__).resolve().parents[1]
INDEX = ROOT / "designs" / "index_finger.toml"


@pytest.mark.parametrize("errors,met,failing", [
    ({"link_mm": 0.004, "bend_deg": 0.003}, True, ()),
    ({"link_mm": 0.5, "bend_deg": 1.0}, True, ()),  # on the precision is within it
    ({"link_mm": 0.51, "bend_deg": 0.2}, False, ("link 0.510 mm > 0.5 mm",)),
    ({"link_mm": 0.1, "bend_deg": 0.2, "twist_deg": 1.5}, False, ("twist 1.500 deg > 1 deg",)),
    ({"link_mm": 0.1, "bend_deg": 0.2, "twist_deg": None}, True, ()),  # no twist target
    ({"link_mm": math.nan, "bend_deg": 0.2}, False, ("link nan mm > 0.5 mm",)),  # NaN is never met
])
def test_verdict_compares_every_error_with_its_precision(errors, met, failing):
    v = verdict(errors, 0.5, 1.0)
    assert v.targets_met is met and v.failing == failing
    line = result_line(v, "converged (relative change 1e-11 < 1e-10) after 7 iterations, objective 1e-05")
    assert line.startswith("RESULT: targets met (every error within 0.5 mm / 1 deg" if met
                           else "RESULT: targets NOT met (" + "; ".join(failing))
    assert line.endswith("; optimiser: converged (relative change 1e-11 < 1e-10) after 7 iterations, "
                         "objective 1e-05")


def test_verdict_reports_the_rounded_recipe_beside_the_exact_design():
    v = verdict({"link_mm": 0.004, "bend_deg": 0.004}, 0.01, 0.05, {"link_mm": 0.013, "bend_deg": 0.053})
    assert v.targets_met and v.rounded_targets_met is False
    line = result_line(v, "x")
    assert "rounded recipe: link 0.013 mm, bend 0.053 deg, NOT within 0.01 mm / 0.05 deg" in line


def _design(out, *extra, toml=INDEX):
    import softjax.cli

    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        rc = softjax.cli.main(["design", str(toml), "--out", str(out), "--starts", "1", "--no-plots", *extra])
    return rc, json.loads((out / "recipe.json").read_text()), buf.getvalue().strip().splitlines()


def test_targets_met_at_the_iteration_limit_is_a_success(tmp_path):
    # 15 iterations: the optimiser's own tests have not fired, but every error is far inside the
    # fabrication rounding (0.5 mm, 1 deg): the designer's question is answered
    rc, rec, lines = _design(tmp_path / "o", "--max-iter", "15")
    opt, v = rec["optimiser"], rec["verdict"]
    assert opt["status"] == "iteration_limit"
    assert v["targets_met"] is True and (v["tolerance_link_mm"], v["tolerance_angle_deg"]) == (0.5, 1.0)
    assert v["max_abs_error"]["link_mm"] <= 0.5 and v["max_abs_error"]["bend_deg"] <= 1.0
    assert v["max_abs_error"] == rec["max_abs_error"]
    assert rc == 0
    assert lines[-1].startswith("RESULT: targets met (every error within 0.5 mm / 1 deg; largest: link ")
    assert lines[-1].endswith(f"; optimiser: {opt['message']}") and "NOT CONVERGED (iteration limit 15" in \
        lines[-1]


def test_a_finer_precision_from_the_design_file_is_not_met_early(tmp_path):
    text = INDEX.read_text()
    assert "[objective]" in text
    toml = tmp_path / "fine.toml"
    toml.write_text(text.replace("[objective]", "[objective]\ntolerance_link_mm = 0.001\n"
                                 "tolerance_bend_deg = 0.001", 1))
    rc, rec, lines = _design(tmp_path / "o", "--max-iter", "15", toml=toml)
    v = rec["verdict"]
    assert (v["tolerance_link_mm"], v["tolerance_angle_deg"]) == (0.001, 0.001)
    assert v["targets_met"] is False and rc == 1
    assert lines[-1].startswith("RESULT: targets NOT met (link ") and "> 0.001 mm" in lines[-1]
