"""Bad input is refused with a sentence naming the file (for files), the key or argument, and the value.

Every file case is a small edit of a shipped file (designs/*.toml) written into tmp_path. Sections:
design files, glove files, pipe-crawler files, file-level problems (bytes, encoding, directories, TOML
syntax), the Python API (make_params / state of tube, bending, textile). CLI cases follow at the end.
"""

import math
import re
from pathlib import Path

import pytest

from softjax import bending, textile, tube
from softjax.actuator import designfile
from softjax.core.errors import DesignFileError
from softjax.crawler import file as crawler_file
from softjax.glove import file as glove_file

ROOT = Path(__file__).resolve().parents[1]
DESIGNS = ROOT / "designs"
INDEX = (DESIGNS / "index_finger.toml").read_text()
THUMB = (DESIGNS / "thumb.toml").read_text()
GLOVE = (DESIGNS / "glove.toml").read_text()
CRAWLER = (DESIGNS / "pipe_crawler.toml").read_text()

LINKS0 = "[79.74, 47.74, 23.90, 21.94],"  # first row of the index finger's targets.link_lengths_mm
_i = INDEX.index("link_lengths_mm = [")
LINKS_BLOCK = INDEX[_i:INDEX.index("\n]", _i) + 2]  # the whole default link matrix
ALL_WEIGHTS = "link_weight_per_mm = 1.0\nbend_weight_per_deg = 1.0\ntwist_weight_per_deg = 1.0"


def _edit(tmp_path, text, old, new, name="bad.toml"):
    assert old in text, old  # every case is an edit of a real file
    p = tmp_path / name
    p.write_text(text.replace(old, new, 1))
    return p


def _refused(load, path, key, excerpt):
    """load(path) raises DesignFileError naming the file, the key and containing excerpt."""
    with pytest.raises(DesignFileError) as e:
        load(path)
    msg = str(e.value)
    assert str(path) in msg, msg
    assert f"'{key}'" in msg, msg
    assert excerpt in msg, msg
    return msg


# ------------------------------------------------------------------------------------------------
# design files (designs/index_finger.toml, designs/thumb.toml)
# ------------------------------------------------------------------------------------------------

DESIGN_CASES = [
    # id, base text, old, new, key named, excerpt of the message
    ("links-nan", INDEX, LINKS0, "[nan, 47.74, 23.90, 21.94],", "targets.link_lengths_mm[0][0]", "got nan"),
    ("links-inf", INDEX, LINKS0, "[79.74, inf, 23.90, 21.94],", "targets.link_lengths_mm[0][1]", "got inf"),
    ("links-negative", INDEX, LINKS0, "[79.74, -47.74, 23.90, 21.94],", "targets.link_lengths_mm[0][1]",
     "= -47.74 mm is outside the allowed range (0, 1000] mm"),
    ("links-text", INDEX, LINKS0, '[79.74, "47.74", 23.90, 21.94],', "targets.link_lengths_mm[0][1]",
     "got the text '47.74'"),
    ("links-bool", INDEX, LINKS0, "[79.74, true, 23.90, 21.94],", "targets.link_lengths_mm[0][1]",
     "got the boolean true"),
    ("links-ragged", INDEX, LINKS0, "[79.74, 47.74, 23.90],", "targets.link_lengths_mm",
     "rows of lengths 3, 4, 4, 4"),
    ("links-flat-list", INDEX, "  " + LINKS0, "  " + LINKS0[1:].replace("],", ","), "targets.link_lengths_mm",
     "list of equally long lists"),
    ("links-scalar", INDEX, LINKS_BLOCK, "link_lengths_mm = 80.0", "targets.link_lengths_mm", "got 80"),
    ("links-columns", INDEX, "[80.57, 50.43, 27.02, 22.40],\n  [82.44, 54.68, 31.03, 23.54],\n"
     "  [85.03, 60.16, 35.92, 25.16],", "[80.57, 50.43, 27.02],\n  [82.44, 54.68, 31.03],\n"
     "  [85.03, 60.16, 35.92],", "targets.link_lengths_mm", "rows of lengths 4, 3, 3, 3"),
    ("grasp-links-nan", INDEX, "[89.00, 46.00, 27.00, 26.00],", "[89.00, nan, 27.00, 26.00],",
     "target_sets.grasp.link_lengths_mm[0][1]", "got nan"),
    ("bend-nan", INDEX, "[12.10, 15.48, 8.29],", "[12.10, nan, 8.29],", "targets.bend_angles_deg[0][1]",
     "got nan"),
    ("bend-out-of-range", INDEX, "[12.10, 15.48, 8.29],", "[12.10, 400, 8.29],",
     "targets.bend_angles_deg[0][1]", "= 400 deg is outside the allowed range [-360, 360] deg"),
    ("twist-nan", THUMB, "twist_angles_deg = [\n  [-8.85,", "twist_angles_deg = [\n  [nan,",
     "targets.twist_angles_deg[0][0]", "got nan"),
    ("pressures-nan", INDEX, "pressures_kpa = [20, 40, 60, 80]", "pressures_kpa = [nan, 40, 60, 80]",
     "targets.pressures_kpa[0]", "got nan"),
    ("pressures-bool", INDEX, "pressures_kpa = [20, 40, 60, 80]", "pressures_kpa = [true, 40, 60, 80]",
     "targets.pressures_kpa[0]", "got the boolean true"),
    ("pressures-negative", INDEX, "pressures_kpa = [20, 40, 60, 80]", "pressures_kpa = [-20, 40, 60, 80]",
     "targets.pressures_kpa[0]", "= -20 kPa is outside the allowed range [0, 10000] kPa"),
    ("pressures-scalar", INDEX, "pressures_kpa = [20, 40, 60, 80]", "pressures_kpa = 20",
     "targets.pressures_kpa", "must be a list of numbers kPa, got 20"),
    ("pressures-count", INDEX, "pressures_kpa = [20, 40, 60, 80]", "pressures_kpa = [20, 40, 60]",
     "targets.pressures_kpa", "has 3 entries for 4 configurations"),
    ("schema", INDEX, 'schema = "softjax.actuator/1"', 'schema = "totally-not-softjax"', "schema",
     "'totally-not-softjax' is not a supported version; supported: 'softjax.actuator/1'"),
    ("schema-number", INDEX, 'schema = "softjax.actuator/1"', "schema = 1", "schema", "must be a string"),
    ("weight-negative", INDEX, "link_weight_per_mm = 1.0", "link_weight_per_mm = -1.0",
     "objective.link_weight_per_mm", "= -1 per mm is outside the allowed range [0, 1e+06] per mm"),
    ("weight-nan", INDEX, "bend_weight_per_deg = 1.0", "bend_weight_per_deg = nan",
     "objective.bend_weight_per_deg", "got nan"),
    ("weights-all-zero", INDEX, ALL_WEIGHTS,
     "link_weight_per_mm = 0.0\nbend_weight_per_deg = 0.0\ntwist_weight_per_deg = 0.0",
     "objective.link_weight_per_mm", "all zero, so there is nothing to optimise"),
    ("published-length-negative", INDEX, "published_length_mm = 70", "published_length_mm = -70",
     "segments[0].published_length_mm", "= -70 mm is outside the allowed range (0, 1000] mm"),
    ("published-alpha-out", INDEX, "published_alpha_deg = 40", "published_alpha_deg = 140",
     "segments[0].published_alpha_deg", "outside the allowed range [-90, 90] deg"),
    ("Ri-huge", INDEX, "Ri_mm = 6.35", "Ri_mm = 1e300", "materials.Ri_mm",
     "= 1e+300 mm is outside the allowed range (0, 100] mm"),
    ("Ri-list", INDEX, "Ri_mm = 6.35", "Ri_mm = [6.35]", "materials.Ri_mm", "not a list"),
    ("Ri-text", INDEX, "Ri_mm = 6.35", 'Ri_mm = "6.35"', "materials.Ri_mm", "got the text '6.35'"),
    ("Ri-bool", INDEX, "Ri_mm = 6.35", "Ri_mm = true", "materials.Ri_mm", "got the boolean true"),
    ("wall-zero", INDEX, "wall_mm = 2.0", "wall_mm = 0.0", "materials.wall_mm",
     "= 0 mm is outside the allowed range (0, 100] mm"),
    ("wall-inf", INDEX, "wall_mm = 2.0", "wall_mm = inf", "materials.wall_mm", "got inf"),
    ("fibre-layer-huge", INDEX, "fibre_layer_mm = 8.89e-4", "fibre_layer_mm = 1e3",
     "materials.fibre_layer_mm", "outside the allowed range (0, 10] mm"),
    ("fibre-density-negative", INDEX, "fibre_density = 13.0", "fibre_density = -13.0",
     "materials.fibre_density", "= -13"),
    ("bending-mu-negative", INDEX, "bending_mu_kpa = 78.0", "bending_mu_kpa = -78.0",
     "materials.bending_mu_kpa", "outside the allowed range (0, 100000] kPa"),
    ("phi-bar-90", INDEX, "phi_bar_deg = 35.0", "phi_bar_deg = 90.0", "materials.phi_bar_deg",
     "outside the allowed range (0, 90) deg"),
    ("bounds-alpha-nan", INDEX, "alpha_deg = [5.0, 50.0]", "alpha_deg = [5.0, nan]", "bounds.alpha_deg[1]",
     "got nan"),
    ("bounds-alpha-bool", INDEX, "alpha_deg = [5.0, 50.0]", "alpha_deg = [true, 50.0]",
     "bounds.alpha_deg[0]", "got the boolean true"),
    ("bounds-alpha-one", INDEX, "alpha_deg = [5.0, 50.0]", "alpha_deg = [5.0]", "bounds.alpha_deg",
     "must be a pair [lo, hi]"),
    ("bounds-alpha-range", INDEX, "alpha_deg = [5.0, 50.0]", "alpha_deg = [5.0, 120.0]",
     "bounds.alpha_deg[1]", "= 120 deg is outside the allowed range [0, 90] deg"),
    ("bounds-pressure-inf", INDEX, "pressure_kpa = [0.0, 80.0]", "pressure_kpa = [0.0, inf]",
     "bounds.pressure_kpa[1]", "got inf"),
    ("segment-alpha-nan", INDEX, "alpha_deg = 5 ", "alpha_deg = nan ", "segments[0].alpha_deg", "got nan"),
    ("segment-alpha-list", INDEX, "alpha_deg = 5 ", "alpha_deg = [5, 6] ", "segments[0].alpha_deg",
     "not a list"),
    ("segment-alpha-bool", INDEX, "alpha_deg = 5 ", "alpha_deg = true ", "segments[0].alpha_deg",
     "got the boolean true"),
    ("segment-alpha-bounds", INDEX, "alpha_deg = 5 ", "alpha_deg = 60 ", "segments[0].alpha_deg",
     "= 60 deg is outside the allowed range [5, 50] deg"),
    ("segment-length-nan", INDEX, "length_mm = 10 ", "length_mm = nan ", "segments[1].length_mm", "got nan"),
    ("starts-zero", INDEX, "starts = 4 ", "starts = 0 ", "optimiser.starts",
     "= 0 is outside the allowed range [1, 1000]"),
    ("starts-float", INDEX, "starts = 4 ", "starts = 4.5 ", "optimiser.starts", "must be an integer"),
    ("starts-bool", INDEX, "starts = 4 ", "starts = true ", "optimiser.starts", "got the boolean true"),
    ("seed-negative", INDEX, "max_iter = 100\nseed = 0", "max_iter = 100\nseed = -1",
     "optimiser.seed", "= -1 is outside the allowed range"),
    ("name-number", INDEX, 'name = "index finger"', "name = 5", "name", "must be a string, got 5"),
]


@pytest.mark.parametrize("base,old,new,key,excerpt", [c[1:] for c in DESIGN_CASES],
                         ids=[c[0] for c in DESIGN_CASES])
def test_design_file_refuses(tmp_path, base, old, new, key, excerpt):
    msg = _refused(designfile.load, _edit(tmp_path, base, old, new), key, excerpt)
    assert "Traceback" not in msg


def test_design_file_huge_Ri_blames_Ri_not_Ro(tmp_path):
    msg = _refused(designfile.load, _edit(tmp_path, INDEX, "Ri_mm = 6.35", "Ri_mm = 1e300"),
                   "materials.Ri_mm", "1e+300")
    assert "Ro" not in msg


def test_design_file_twist_weight_alone_counts_only_with_a_twisting_segment(tmp_path):
    zero_lb = "link_weight_per_mm = 0.0\nbend_weight_per_deg = 0.0\ntwist_weight_per_deg = 1.0"
    # the index finger has no twisting segment: a twist weight alone leaves nothing to optimise
    _refused(designfile.load, _edit(tmp_path, INDEX, ALL_WEIGHTS, zero_lb), "objective.link_weight_per_mm",
             "all zero")
    # the thumb has one: the same weights are a valid (twist-only) objective
    df = designfile.load(_edit(tmp_path, THUMB, ALL_WEIGHTS, zero_lb, "thumb.toml"))
    assert (df.weights.link_mm, df.weights.bend_deg, df.weights.twist_deg) == (0.0, 0.0, 1.0)


# ------------------------------------------------------------------------------------------------
# glove files (designs/glove.toml)
# ------------------------------------------------------------------------------------------------

G_LINKS = "link_lengths_mm = [89.0, 46.0, 27.0, 26.0]"
G_ANGLES = "joint_angles_deg = [52.0, 56.0, 38.0]"
GLOVE_CASES = [
    ("links-nan", G_LINKS, "link_lengths_mm = [nan, 46.0, 27.0, 26.0]", "fingers.index.link_lengths_mm[0]",
     "got nan"),
    ("links-inf", G_LINKS, "link_lengths_mm = [89.0, inf, 27.0, 26.0]", "fingers.index.link_lengths_mm[1]",
     "got inf"),
    ("links-bool", G_LINKS, "link_lengths_mm = [89.0, true, 27.0, 26.0]",
     "fingers.index.link_lengths_mm[1]", "got the boolean true"),
    ("links-text", G_LINKS, 'link_lengths_mm = [89.0, "46", 27.0, 26.0]',
     "fingers.index.link_lengths_mm[1]", "got the text '46'"),
    ("links-negative", G_LINKS, "link_lengths_mm = [89.0, -46.0, 27.0, 26.0]",
     "fingers.index.link_lengths_mm[1]", "= -46 mm is outside the allowed range (0, 1000] mm"),
    ("links-scalar", G_LINKS, "link_lengths_mm = 89.0", "fingers.index.link_lengths_mm",
     "must be a list of numbers mm, got 89"),
    ("links-matrix", G_LINKS, "link_lengths_mm = [[89.0, 46.0, 27.0, 26.0]]",
     "fingers.index.link_lengths_mm[0]", "not a list"),
    ("angles-nan", G_ANGLES, "joint_angles_deg = [nan, 56.0, 38.0]", "fingers.index.joint_angles_deg[0]",
     "got nan"),
    ("angles-bool", G_ANGLES, "joint_angles_deg = [true, 56.0, 38.0]", "fingers.index.joint_angles_deg[0]",
     "got the boolean true"),
    ("angles-zero", G_ANGLES, "joint_angles_deg = [0.0, 56.0, 38.0]", "fingers.index.joint_angles_deg[0]",
     "= 0 deg is outside the allowed range (0, 180) deg"),
    ("angles-empty", G_ANGLES, "joint_angles_deg = []", "fingers.index.joint_angles_deg",
     "at least one joint"),
    ("joint-names-numbers", G_ANGLES, G_ANGLES + "\njoint_names = [1, 2, 3]", "fingers.index.joint_names",
     "must be a list of strings"),
    ("joint-names-twice", G_ANGLES, G_ANGLES + '\njoint_names = ["A", "A", "B"]',
     "fingers.index.joint_names", "3 distinct strings"),
    ("finger-lmax-list", G_ANGLES, G_ANGLES + "\nmax_bending_length_mm = [30.0]",
     "fingers.index.max_bending_length_mm", "not a list"),
    ("width-inf", "width_range_mm = [10.0, 15.0]", "width_range_mm = [10, inf]",
     "requirements.width_range_mm[1]", "got inf"),
    ("width-nan", "width_range_mm = [10.0, 15.0]", "width_range_mm = [nan, 15.0]",
     "requirements.width_range_mm[0]", "got nan"),
    ("width-microns", "width_range_mm = [10.0, 15.0]", "width_range_mm = [1e-6, 2e-6]",
     "requirements.width_range_mm", "thinner than its own wall; allowed widths [1.88, 100] mm"),
    ("width-huge", "width_range_mm = [10.0, 15.0]", "width_range_mm = [10.0, 500.0]",
     "requirements.width_range_mm[1]", "= 500 mm is outside the allowed range (0, 100] mm"),
    ("width-scalar", "width_range_mm = [10.0, 15.0]", "width_range_mm = 12.0", "requirements.width_range_mm",
     "must be a pair [lo, hi]"),
    ("width-bool", "width_range_mm = [10.0, 15.0]", "width_range_mm = [true, 15.0]",
     "requirements.width_range_mm[0]", "got the boolean true"),
    ("plimit-nan", "pressure_limit_kpa = 240", "pressure_limit_kpa = nan", "requirements.pressure_limit_kpa",
     "got nan"),
    ("plimit-text", "pressure_limit_kpa = 240", 'pressure_limit_kpa = "240"',
     "requirements.pressure_limit_kpa", "got the text '240'"),
    ("plimit-list", "pressure_limit_kpa = 240", "pressure_limit_kpa = [240]",
     "requirements.pressure_limit_kpa", "not a list"),
    ("plimit-bool", "pressure_limit_kpa = 240", "pressure_limit_kpa = true",
     "requirements.pressure_limit_kpa", "got the boolean true"),
    ("margin-nan", "balloon_margin = 0.95", "balloon_margin = nan", "requirements.balloon_margin", "got nan"),
    ("margin-zero", "balloon_margin = 0.95", "balloon_margin = 0.0", "requirements.balloon_margin",
     "outside the allowed range (0, 1]"),
    ("min-straight-negative", "min_straight_length_mm = 8.0", "min_straight_length_mm = -8.0",
     "requirements.min_straight_length_mm", "outside the allowed range [0, 1000] mm"),
    ("lmax-nan", "max_bending_length_mm = 30.0", "max_bending_length_mm = nan",
     "requirements.max_bending_length_mm", "got nan"),
    ("shared-width-number", "shared_width = true", "shared_width = 1", "requirements.shared_width",
     "must be true or false, got 1"),
    ("thickness-huge", "thickness_mm = 0.6", "thickness_mm = 60.0", "textiles.thickness_mm",
     "= 60 mm is outside the allowed range (0, 10] mm"),
    ("thumb-negative", "bending_length_mm = 50.0", "bending_length_mm = -50.0", "thumb.bending_length_mm",
     "outside the allowed range (0, 1000] mm"),
    ("thumb-inf", "bending_length_mm = 50.0", "bending_length_mm = inf", "thumb.bending_length_mm",
     "got inf"),
    ("schema", 'schema = "softjax.glove/1"', 'schema = "totally-not-softjax"', "schema",
     "supported: 'softjax.glove/1'"),
    ("schema-design", 'schema = "softjax.glove/1"', 'schema = "softjax.actuator/1"', "schema",
     "not a supported version"),
]


@pytest.mark.parametrize("old,new,key,excerpt", [c[1:] for c in GLOVE_CASES], ids=[c[0] for c in GLOVE_CASES])
def test_glove_file_refuses(tmp_path, old, new, key, excerpt):
    _refused(glove_file.load, _edit(tmp_path, GLOVE, old, new, "glove.toml"), key, excerpt)


# ------------------------------------------------------------------------------------------------
# pipe-crawler files (designs/pipe_crawler.toml)
# ------------------------------------------------------------------------------------------------

CRAWLER_CASES = [
    ("schema", 'schema = "softjax.pipe_crawler/1"', 'schema = "softjax.pipe_crawler/9"', "schema",
     "supported: 'softjax.pipe_crawler/1'"),
    ("diameter-nan", "pipe_diameter_mm = 13.0", "pipe_diameter_mm = nan", "pipe_diameter_mm", "got nan"),
    ("diameter-negative", "pipe_diameter_mm = 13.0", "pipe_diameter_mm = -13.0", "pipe_diameter_mm",
     "outside the allowed range (0, 1000] mm"),
    ("clearance-negative", "clearance_mm = 0.5", "clearance_mm = -0.5", "clearance_mm",
     "outside the allowed range [0, 6.5) mm"),
    ("Ri-huge", "Ri_mm = 3.0", "Ri_mm = 1e300", "materials.Ri_mm",
     "= 1e+300 mm is outside the allowed range"),
    ("pressure-bool", "pressure_kpa = 100.0", "pressure_kpa = true", "segments[0].pressure_kpa",
     "got the boolean true"),
    ("pressure-list", "pressure_kpa = 100.0", "pressure_kpa = [100.0]", "segments[0].pressure_kpa",
     "not a list"),
    ("alpha-nan", "alpha_deg = 50.0", "alpha_deg = nan", "segments[0].alpha_deg", "got nan"),
    ("alpha-bounds-inf", "alpha_bounds_deg = [20.0, 70.0]", "alpha_bounds_deg = [20.0, inf]",
     "segments[0].alpha_bounds_deg[1]", "got inf"),
    ("wall-bounds-nan", "wall_bounds_mm = [0.5, 2.5]", "wall_bounds_mm = [nan, 2.5]",
     "segments[0].wall_bounds_mm[0]", "got nan"),
    ("twist-nan", "twist_deg = -45.0", "twist_deg = nan", "segments[3].twist_deg", "got nan"),
    ("starts-zero", "starts = 2 ", "starts = 0 ", "optimiser.starts", "outside the allowed range [1, 1000]"),
]


@pytest.mark.parametrize("old,new,key,excerpt", [c[1:] for c in CRAWLER_CASES],
                         ids=[c[0] for c in CRAWLER_CASES])
def test_pipe_crawler_file_refuses(tmp_path, old, new, key, excerpt):
    _refused(crawler_file.load, _edit(tmp_path, CRAWLER, old, new), key, excerpt)


# ------------------------------------------------------------------------------------------------
# file-level problems: bytes, encoding, directories, TOML syntax (every loader)
# ------------------------------------------------------------------------------------------------

LOADERS = {"design": (designfile.load, INDEX), "glove": (glove_file.load, GLOVE),
           "pipe_crawler": (crawler_file.load, CRAWLER)}


@pytest.mark.parametrize("kind", list(LOADERS))
def test_non_utf8_file_is_a_design_file_error_naming_the_file(tmp_path, kind):
    load, text = LOADERS[kind]
    p = tmp_path / "latin1.toml"
    p.write_bytes(text.replace('name = "', 'name = "caf\xe9 ', 1).encode("latin-1"))
    with pytest.raises(DesignFileError) as e:
        load(p)
    msg = str(e.value)
    line = text[: text.index('name = "')].count("\n") + 1
    assert str(p) in msg and "UTF-8" in msg and "0xe9" in msg and f"line {line}," in msg


@pytest.mark.parametrize("kind", list(LOADERS))
def test_a_directory_is_not_reported_as_missing(tmp_path, kind):
    with pytest.raises(DesignFileError, match=re.escape(f"{tmp_path}: is a directory")):
        LOADERS[kind][0](tmp_path)


@pytest.mark.parametrize("kind", list(LOADERS))
def test_a_missing_file_names_the_file(tmp_path, kind):
    with pytest.raises(FileNotFoundError, match=re.escape(str(tmp_path / "nope.toml"))):
        LOADERS[kind][0](tmp_path / "nope.toml")


@pytest.mark.parametrize("kind", list(LOADERS))
def test_toml_syntax_error_names_file_line_and_column(tmp_path, kind):
    load, text = LOADERS[kind]
    lines = text.splitlines()
    i = next(n for n, line in enumerate(lines) if line.startswith("name = "))
    lines[i] = "name = [unclosed"
    p = tmp_path / "syntax.toml"
    p.write_text("\n".join(lines))
    with pytest.raises(DesignFileError) as e:
        load(p)
    msg = str(e.value)
    assert str(p) in msg and "not valid TOML" in msg and "line" in msg and "column" in msg


def test_a_byte_order_mark_is_harmless(tmp_path):
    p = tmp_path / "bom.toml"
    p.write_bytes(b"\xef\xbb\xbf" + INDEX.encode())
    assert designfile.load(p).name == "index finger"


# ------------------------------------------------------------------------------------------------
# Python API: make_params of tube / bending / textile, tube.state
# ------------------------------------------------------------------------------------------------

NAN, INF = math.nan, math.inf
API_CASES = [
    # id, function, keyword arguments, argument named, excerpt
    ("tube-Ri-nan", tube.make_params, {"Ri": NAN}, "Ri", "not finite"),
    ("tube-Ri-inf", tube.make_params, {"Ri": INF}, "Ri", "not finite"),
    ("tube-Ri-text", tube.make_params, {"Ri": "6.35"}, "Ri", "got the text '6.35'"),
    ("tube-Ri-bool", tube.make_params, {"Ri": True}, "Ri", "got the boolean True"),
    ("tube-Ri-list1", tube.make_params, {"Ri": [6.35]}, "Ri", "single number"),
    ("tube-Ri-list2", tube.make_params, {"Ri": [6.35, 7.0]}, "Ri", "single number"),
    ("tube-Ri-huge", tube.make_params, {"Ri": 1e300}, "Ri", "outside the allowed range (0, 1000] mm"),
    ("tube-wall-negative", tube.make_params, {"wall": -1.0}, "wall", "outside the allowed range"),
    ("tube-alpha-nan", tube.make_params, {"alpha_deg": (NAN, -40.0)}, "alpha_deg", "not finite"),
    ("tube-alpha-bool", tube.make_params, {"alpha_deg": (True, -40.0)}, "alpha_deg", "boolean"),
    ("tube-alpha-text", tube.make_params, {"alpha_deg": ("40", -40.0)}, "alpha_deg", "text"),
    ("tube-alpha-range", tube.make_params, {"alpha_deg": (100.0, -40.0)}, "alpha_deg", "[-90, 90] deg"),
    ("tube-mu-negative", tube.make_params, {"mu_kpa": -5.0}, "mu_kpa", "outside the allowed range"),
    ("tube-mu-list", tube.make_params, {"mu_kpa": [5.0]}, "mu_kpa", "single number"),
    ("tube-E-nan", tube.make_params, {"E_mpa": NAN}, "E_mpa", "not finite"),
    ("tube-density-negative", tube.make_params, {"fibre_density": -1.0}, "fibre_density", "outside"),
    ("bending-Ri-Ro-text", bending.make_params, {"Ri": "6.35", "Ro": "5"}, "Ri", "got the text '6.35'"),
    ("bending-Ri-nan", bending.make_params, {"Ri": NAN}, "Ri", "not finite"),
    ("bending-Ri-bool", bending.make_params, {"Ri": True}, "Ri", "boolean"),
    ("bending-Ri-list", bending.make_params, {"Ri": [6.35]}, "Ri", "single number"),
    ("bending-Ro-list", bending.make_params, {"Ro": [9.0]}, "Ro", "single number"),
    ("bending-Ro-small", bending.make_params, {"Ro": 5.0}, "Ro", "must be larger than Ri"),
    ("bending-mu-list", bending.make_params, {"mu_kpa": [78.0]}, "mu_kpa", "single number"),
    ("bending-mu-negative", bending.make_params, {"mu_kpa": -78.0}, "mu_kpa", "outside"),
    ("bending-phi-90", bending.make_params, {"phi_bar_deg": 90.0}, "phi_bar_deg", "(0, 90) deg"),
    ("bending-alpha-bool", bending.make_params, {"alpha_deg": (True, -5.0)}, "alpha_deg", "boolean"),
    ("textile-width-nan", textile.make_params, {"width": NAN}, "width", "not finite"),
    ("textile-width-text", textile.make_params, {"width": "20"}, "width", "text"),
    ("textile-width-bool", textile.make_params, {"width": True}, "width", "boolean"),
    ("textile-width-list", textile.make_params, {"width": [20.0]}, "width", "single number"),
    ("textile-length-inf", textile.make_params, {"length": INF}, "length", "not finite"),
    ("textile-thickness-negative", textile.make_params, {"thickness": -0.6}, "thickness", "outside"),
    ("textile-top-unknown", textile.make_params, {"top": "denim"}, "top", "unknown material 'denim'"),
    ("textile-stiff-nan", textile.make_params, {"top_stiff": NAN}, "top_stiff", "not finite"),
]


@pytest.mark.parametrize("fn,kw,name,excerpt", [c[1:] for c in API_CASES], ids=[c[0] for c in API_CASES])
def test_make_params_refuses(fn, kw, name, excerpt):
    with pytest.raises(ValueError) as e:
        fn(**kw)
    msg = str(e.value)
    assert not isinstance(e.value, TypeError)
    assert msg.startswith(name) and excerpt in msg, msg


@pytest.mark.parametrize("n_ramp", [0, -1, True, 2.5])
def test_tube_state_refuses_a_bad_n_ramp(n_ramp):
    with pytest.raises(ValueError, match=r"n_ramp = .* is outside the allowed range \[1, inf\)"):
        tube.state(tube.make_params(), 10.0, n_ramp=n_ramp)


def test_bending_huge_Ri_blames_Ri():
    with pytest.raises(ValueError) as e:
        bending.make_params(Ri=1e300)
    assert str(e.value).startswith("Ri = 1e+300 mm") and "Ro" not in str(e.value)


# ------------------------------------------------------------------------------------------------
# CLI cases (added separately)
# ------------------------------------------------------------------------------------------------
#
# Every case runs ``softjax.cli.main`` in-process and must exit 2 (argparse's own exit or the one-line
# ``softjax <cmd>: error: ...``) before any work, with the last stderr line naming the option or the
# file. "{tmp}" in an argument is replaced by the test's tmp_path; the fixture files below are made there.

CLI_DESIGN = str(DESIGNS / "index_finger.toml")
CLI_GLOVE = str(DESIGNS / "glove.toml")
CLI_CASES = [
    # id, argv, needles in the last stderr line
    ("design-starts-0", ["design", CLI_DESIGN, "--out", "{tmp}/o", "--starts", "0"],
     ["--starts must be an integer in [1, 1000], got 0"]),
    ("design-starts-negative", ["design", CLI_DESIGN, "--out", "{tmp}/o", "--starts", "-2"],
     ["--starts must be an integer in [1, 1000], got -2"]),
    ("design-starts-float", ["design", CLI_DESIGN, "--out", "{tmp}/o", "--starts", "1.5"],
     ["--starts must be an integer in [1, 1000], got '1.5'"]),
    ("design-max-iter-0", ["design", CLI_DESIGN, "--out", "{tmp}/o", "--max-iter", "0"],
     ["--max-iter must be an integer in [1, 1000000], got 0"]),
    ("design-max-iter-negative", ["design", CLI_DESIGN, "--out", "{tmp}/o", "--max-iter", "-1"],
     ["--max-iter must be an integer in [1, 1000000], got -1"]),
    ("design-max-iter-text", ["design", CLI_DESIGN, "--out", "{tmp}/o", "--max-iter", "many"],
     ["--max-iter", "'many'"]),
    ("design-no-out", ["design", CLI_DESIGN], ["--out"]),
    ("design-bad-method", ["design", CLI_DESIGN, "--out", "{tmp}/o", "--method", "sgd"],
     ["--method", "'sgd'"]),
    ("design-bad-follow", ["design", CLI_DESIGN, "--out", "{tmp}/o", "--follow", "left"],
     ["--follow", "'left'"]),
    ("design-missing-file", ["design", "{tmp}/missing.toml", "--out", "{tmp}/o"],
     ["design file", "{tmp}/missing.toml", "no such file"]),
    ("design-directory", ["design", "{tmp}/adir", "--out", "{tmp}/o"],
     ["design file", "{tmp}/adir", "is a directory"]),
    ("design-not-utf8", ["design", "{tmp}/latin1.toml", "--out", "{tmp}/o"],
     ["design file", "{tmp}/latin1.toml", "not UTF-8", "0xe9", "line 2, column"]),
    ("design-out-existing-file", ["design", CLI_DESIGN, "--out", "{tmp}/afile"],
     ["--out", "{tmp}/afile", "existing file"]),
    ("design-out-under-a-file", ["design", CLI_DESIGN, "--out", "{tmp}/afile/sub"],
     ["--out", "{tmp}/afile", "is a file, not a folder"]),
    ("design-out-empty", ["design", CLI_DESIGN, "--out", ""], ["--out must name a folder"]),
    ("design-out-foreign-files", ["design", CLI_DESIGN, "--out", "{tmp}/adir"],
     ["--out", "{tmp}/adir", "notes.txt"]),
    ("glove-missing-file", ["glove", "{tmp}/missing.toml", "--out", "{tmp}/o"],
     ["glove file", "{tmp}/missing.toml", "no such file"]),
    ("glove-directory", ["glove", "{tmp}/adir", "--out", "{tmp}/o"],
     ["glove file", "{tmp}/adir", "directory"]),
    ("glove-not-utf8", ["glove", "{tmp}/latin1.toml", "--out", "{tmp}/o"],
     ["glove file", "{tmp}/latin1.toml", "not UTF-8"]),
    ("glove-out-existing-file", ["glove", CLI_GLOVE, "--out", "{tmp}/afile"], ["--out", "existing file"]),
    ("glove-both-widths", ["glove", CLI_GLOVE, "--out", "{tmp}/o", "--shared-width", "--per-finger-width"],
     ["--per-finger-width", "--shared-width"]),
    ("glove-no-out", ["glove", CLI_GLOVE], ["--out"]),
    ("map-chunk-0", ["map", "extension", "--out", "{tmp}/o", "--chunk", "0"],
     ["--chunk must be a positive integer, got 0"]),
    ("map-chunk-negative", ["map", "extension", "--out", "{tmp}/o", "--chunk", "-16"],
     ["--chunk must be a positive integer, got -16"]),
    ("map-x-zero-points", ["map", "extension", "--out", "{tmp}/o", "--x", "5", "85", "0"],
     ["--x: number of points N = 0"]),
    ("map-y-fractional-points", ["map", "twist", "--out", "{tmp}/o", "--y", "0", "80", "2.5"],
     ["--y: number of points N = 2.5"]),
    ("map-x-two-numbers", ["map", "extension", "--x", "5", "85"], ["--x", "expected 3 arguments"]),
    ("map-bad-name", ["map", "stretch"], ["'stretch'", "invalid choice"]),
    ("map-bad-data", ["map", "extension", "--data", "xls"], ["--data", "'xls'"]),
    ("map-custom-without-model", ["map", "custom", "--out", "{tmp}/o", "--x", "1", "2", "3"], ["--model"]),
    ("map-out-existing-file", ["map", "bending", "--out", "{tmp}/afile"], ["--out", "{tmp}/afile"]),
    ("map-out-current-folder", ["map", "bending", "--out", "."], ["--out", "current folder"]),
    ("demo-steps-1", ["demo", "--out", "{tmp}/o", "--steps", "1"],
     ["--steps must be an integer >= 2, got 1"]),
    ("demo-steps-0", ["demo", "--out", "{tmp}/o", "--steps", "0"],
     ["--steps must be an integer >= 2, got 0"]),
    ("demo-pmax-negative", ["demo", "--out", "{tmp}/o", "--pmax", "-5"], ["--pmax", "-5"]),
    ("demo-out-existing-file", ["demo", "--out", "{tmp}/afile"], ["--out", "existing file"]),
]


@pytest.fixture
def cli_tmp(tmp_path, monkeypatch):
    """tmp_path with a file, a folder holding a foreign file and a Latin-1 file; cwd = tmp_path."""
    import softjax.io.outputs as outputs

    monkeypatch.setattr(outputs, "install_interrupt_handler", lambda *a, **k: None)  # in-process
    monkeypatch.chdir(tmp_path)
    (tmp_path / "afile").write_text("not a folder")
    (tmp_path / "adir").mkdir()
    (tmp_path / "adir" / "notes.txt").write_text("keep")
    latin1 = 'schema = "softjax.actuator/1"\nname = "caf\xe9"\n'.encode("latin-1")
    (tmp_path / "latin1.toml").write_bytes(latin1)
    return tmp_path


@pytest.mark.parametrize("argv,needles", [c[1:] for c in CLI_CASES], ids=[c[0] for c in CLI_CASES])
def test_cli_refuses(cli_tmp, capsys, argv, needles):
    from softjax import cli

    argv = [a.replace("{tmp}", str(cli_tmp)) for a in argv] + ["--no-cache"]
    try:
        rc = cli.main(argv)
    except SystemExit as exc:  # argparse errors
        rc = exc.code
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2, (rc, err)
    line = err[-1]
    assert line.startswith(f"softjax {argv[0]}: error: "), err
    for n in needles:
        assert n.replace("{tmp}", str(cli_tmp)) in line, (n, line)
    assert not (cli_tmp / "o").exists()  # nothing was written
    assert (cli_tmp / "afile").read_text() == "not a folder" and (cli_tmp / "adir" / "notes.txt").exists()


# --------------------------------------------------------------- held constraints no state reaches
@pytest.mark.parametrize("mode,constraint,named,free", [
    ("blocked_twist", 1e6, "twist held at 1e+06 deg/mm", "twist"),
    ("blocked_extension", 5.0, "lambda_z held at 5", "lambda_z"),
], ids=["twist-1e6", "lambda-5"])
def test_an_unreachable_constraint_is_named_with_what_the_tube_can_hold(mode, constraint, named, free):
    from softjax.core.errors import SoftjaxError

    with pytest.raises(SoftjaxError) as e:
        tube.state(tube.make_params(alpha_deg=(30.0, -30.0)), 10.0, opts=tube.Options(mode=mode),
                   constraint=constraint)
    msg = str(e.value)
    assert named in msg and "inf kPa" not in msg, msg
    # the free tube's value at that pressure and the held values found ok on the way to the asked one
    m = re.search(rf"held states are ok from it up to {free} (-?[0-9.e+-]+)", msg)
    assert f"the free tube at 10 kPa has {free}" in msg and m, msg
    reached = float(m.group(1))
    if mode == "blocked_twist":
        assert 0.0 < reached < 100.0  # deg/mm: between the free tube's ~0 and the 1e6 asked
        ok = tube.state(tube.make_params(alpha_deg=(30.0, -30.0)), 10.0, opts=tube.Options(mode=mode),
                        constraint=reached)
        assert ok.ok and abs(ok.tau_deg_per_mm - reached) < 1e-3 * reached  # the message rounds to 4 digits
    else:
        assert 1.0 < reached < 5.0  # between the free tube's 1.03 and the 5 asked


@pytest.mark.parametrize("constraint", [1e-9, 0.05, 11.0, 100.0])
def test_a_held_stretch_outside_what_an_elastomer_survives_is_refused(constraint):
    with pytest.raises(ValueError, match=r"constraint = .* \(lambda_z\) is outside the allowed range "
                                         r"\[0\.1, 10\]"):
        tube.state(tube.make_params(), 10.0, opts=tube.Options(mode="blocked_extension"),
                   constraint=constraint)
