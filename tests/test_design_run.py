"""The library entry point behind ``softjax design``: a short run from the file recovers the targets."""

import json

import numpy as np
import pytest

import softjax
from softjax.actuator import designfile
from softjax.core.errors import DesignFileError
from softjax.core.optim import STOP_REASONS
from softjax.io.jsonio import write_json
from softjax.reports import recipe as recipe_report

FILE = "designs/index_finger.toml"


def test_design_file_from_the_source_guess_matches_targets(tmp_path):
    pb, ev, sim, res = softjax.actuator.design_file(FILE, starts=1, max_iter=40)
    t = pb.targets
    assert sim.links_mm.shape == np.asarray(t.links_mm).shape
    np.testing.assert_allclose(sim.links_mm, t.links_mm, atol=0.5)  # mm
    np.testing.assert_allclose(sim.bends_deg, t.bends_deg, atol=0.5)  # deg
    assert np.all(sim.feasible)
    # the recipe reports the design whose objective was minimised: its objective is that of the
    # evaluated design, and its fibre angles and lengths are that design's
    df = designfile.load(FILE)
    rec = recipe_report.build(pb, df, ev, sim, res, "default", softjax.__version__, 0.0)
    np.testing.assert_allclose(rec["objective"]["value"], np.sum(ev.residuals**2), rtol=1e-9)
    for i, seg in enumerate(rec["segments"]):
        np.testing.assert_allclose(seg["fibre_angles_deg"][0], np.degrees(ev.alpha[i]), rtol=1e-12)
        np.testing.assert_allclose(seg["initial_length_mm"], ev.l0[i], rtol=1e-12)
    assert rec["solver"]["method"] == "lm" and rec["solver"]["stopped_by"] in STOP_REASONS
    path = write_json(rec, tmp_path / "out" / "recipe.json")  # standard JSON, atomic
    assert json.loads(path.read_text())["objective"]["value"] == rec["objective"]["value"]


def test_design_file_rejects_a_missing_file(tmp_path):
    with pytest.raises((DesignFileError, FileNotFoundError)):
        softjax.actuator.design_file(tmp_path / "none.toml")
