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


def test_the_optimisation_is_timed_by_its_caller():
    """The numerical result carries no timing: design_timed measures the optimiser's call, and
    recipe.json's solver.wall_s and total_s are the seconds the caller passes in."""
    from softjax.actuator.run import Timing, design_timed
    from softjax.actuator.segments import ElastomerModels
    from softjax.core.optim import OptResult

    assert "wall_s" not in OptResult._fields
    df = designfile.load(FILE)
    pb, ev, sim, res, timing = design_timed(df, ElastomerModels(df.actuator.materials), starts=1, max_iter=3,
                                            verbose=None)
    assert isinstance(timing, Timing) and timing.optimisation > 0
    rec = recipe_report.build(pb, df, ev, sim, res, "default", "t", 2.5, timing.optimisation)
    assert rec["solver"]["wall_s"] == timing.optimisation and rec["solver"]["total_s"] == 2.5


def test_design_file_rejects_a_missing_file(tmp_path):
    with pytest.raises((DesignFileError, FileNotFoundError)):
        softjax.actuator.design_file(tmp_path / "none.toml")
