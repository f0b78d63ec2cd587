"""Pipe crawler (source ch. 3): design file validation and a segment designed by exact gradients."""

import dataclasses
from pathlib import Path

import numpy as np
import pytest

from softjax.design import pipe_crawler as pc
from softjax.errors import DesignFileError

ROOT = Path(__file__).resolve().parents[1]
FILE = ROOT / "designs" / "pipe_crawler.toml"


def test_file_parses_and_errors_name_the_key(tmp_path):
    c = pc.load(FILE)
    assert [s.role for s in c.segments] == ["anchor", "extender", "anchor", "rotator"]
    assert c.pipe_diameter_mm == 13.0
    bad = tmp_path / "bad.toml"
    bad.write_text(FILE.read_text().replace('role = "rotator"', 'role = "spinner"'))
    with pytest.raises(DesignFileError, match=r"bad.toml: key 'segments\[3\].role'"):
        pc.load(bad)
    bad.write_text(FILE.read_text().replace("twist_deg = -45.0", ""))
    with pytest.raises(DesignFileError, match=r"missing key 'segments\[3\].twist_deg'"):
        pc.load(bad)
    bad.write_text(FILE.read_text().replace("pipe_diameter_mm = 13.0", "pipe_diameter_in = 0.5"))
    with pytest.raises(DesignFileError, match=r"wrong unit 'in'"):
        pc.load(bad)


def test_rotator_turns_the_prongs_by_the_target_angle_below_its_limit():
    c = pc.load(FILE)
    c = dataclasses.replace(c, segments=(c.segments[3],))
    (r,) = pc.design(c, starts=2)
    assert r["on_loaded_branch"] and r["below_limit"]
    np.testing.assert_allclose(r["twist_deg"], -45.0, atol=1e-3)
    assert r["stroke_mm"] > 0  # it extends while it twists
    assert len(r["fibre_angles_deg"]) == 1
