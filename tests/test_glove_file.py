"""Glove design files and the actuator layout (docs/physics.md section 6): parsing, errors naming file and
key, section-6 lengths, dropping/merging, tip closure, plane geometry. Pure NumPy: no textile solves."""

import dataclasses

import numpy as np
import pytest

from softjax.core.errors import DesignFileError
from softjax.glove import file as glove_file
from softjax.glove import layout as gl

FILE = "designs/glove.toml"
TABLE_B1 = {"index": ([52, 56, 38], [89, 46, 27, 26]), "middle": ([56, 52, 44], [85, 51, 31, 28]),
            "ring": ([50, 48, 40], [77, 47, 27, 28]), "little": ([46, 32, 36], [70, 38, 19, 26])}
JOINTS = ("MCP", "PIP", "DIP")


def test_glove_file_holds_table_b1_and_the_requirements():
    spec = glove_file.load(FILE)
    assert spec.pressure_limit_kpa == 240.0 and spec.width_range_mm == (10.0, 15.0)
    assert spec.min_straight_length_mm == 8.0 and spec.max_bending_length_mm == 30.0
    assert spec.definition == "hoop" and spec.shared_width and spec.thumb_length_mm == 50.0
    assert 0 < spec.balloon_margin <= 1
    assert [f.name for f in spec.fingers] == list(TABLE_B1)
    for f in spec.fingers:
        ang, links = TABLE_B1[f.name]
        assert f.joint_angles_deg == tuple(map(float, ang)) and f.link_lengths_mm == tuple(map(float, links))
        assert f.joint_names == JOINTS


def _write(tmp_path, text):
    p = tmp_path / "g.toml"
    p.write_text(text)
    return p


GOOD = open(FILE).read()


@pytest.mark.parametrize("old,new,key", [
    ("pressure_limit_kpa = 240", "pressure_limit_bar = 2.4", "requirements.pressure_limit_bar"),
    ("pressure_limit_kpa = 240", "pressure_limit_kpa = -5", "requirements.pressure_limit_kpa"),
    ("balloon_margin = 0.95", "balloon_margin = 1.5", "requirements.balloon_margin"),
    ("width_range_mm = [10.0, 15.0]", "width_range_mm = [15.0, 10.0]", "requirements.width_range_mm"),
    ("min_straight_length_mm = 8.0", "min_straight_length = 8.0", "requirements.min_straight_length"),
    ("joint_angles_deg = [52.0, 56.0, 38.0]", "joint_angles_deg = [52.0, 56.0]",
     "fingers.index.link_lengths_mm"),
    ("joint_angles_deg = [52.0, 56.0, 38.0]", "joint_angles_deg = [52.0, 200.0, 38.0]",
     "fingers.index.joint_angles_deg[1]"),
    ("link_lengths_mm = [89.0, 46.0, 27.0, 26.0]", "link_lengths_mm = [89.0, 0.0, 27.0, 26.0]",
     "fingers.index.link_lengths_mm[1]"),
    ('definition = "hoop"', 'definition = "pv"', "definition"),
    ('top = "Raschel knit 24710 + TPU film"', 'top = "denim"', "textiles.top"),
    ("bending_length_mm = 50.0", "bending_length_cm = 5.0", "thumb.bending_length_cm"),
])
def test_bad_files_name_the_file_and_the_key(tmp_path, old, new, key):
    assert old in GOOD
    p = _write(tmp_path, GOOD.replace(old, new, 1))
    with pytest.raises(DesignFileError) as exc:
        glove_file.load(p)
    msg = str(exc.value)
    assert str(p) in msg and key in msg


def test_missing_table_and_unknown_key(tmp_path):
    p = _write(tmp_path, GOOD.replace("[requirements]", "[requirement]"))
    with pytest.raises(DesignFileError, match="requirement"):
        glove_file.load(p)
    with pytest.raises(FileNotFoundError):
        glove_file.load(tmp_path / "none.toml")


def test_section6_lengths_exact():
    om = 1.8
    for ang, links in TABLE_B1.values():
        Lb, Ls = gl.section6_lengths(links, ang, om)
        np.testing.assert_allclose(Lb, np.array(ang) / om, rtol=1e-15)
        L = np.array(links, float)
        expect = [L[0] - Lb[0] / 2, L[1] - Lb[0] / 2 - Lb[1] / 2, L[2] - Lb[1] / 2 - Lb[2] / 2,
                  L[3] - Lb[2] / 2]
        np.testing.assert_allclose(Ls, expect, rtol=1e-15)
        # links are recovered: straight + halves of the neighbouring bending segments
        np.testing.assert_allclose(Ls + np.r_[0, Lb / 2] + np.r_[Lb / 2, 0], L, rtol=1e-15)


def test_drop_merge_keeps_joint_angles_and_lands_on_the_tip():
    ang, links = TABLE_B1["index"]
    om = 56.0 / 30.0
    lay = gl.layout(links, ang, JOINTS, om, 8.0)
    names = [s.name for s in lay.segments]
    assert names == ["s1", "mcp", "s2", "pip+dip", "s4"]
    assert [d.name for d in lay.dropped] == ["s3"] and lay.dropped[0].between == ("PIP", "DIP")
    raw = {s.name: s for s in lay.raw}
    fin = {s.name: s for s in lay.segments}
    np.testing.assert_allclose(raw["s3"].length_mm, 27 - 28 / om - 19 / om, rtol=1e-14)
    # unchanged segments keep their section-6 lengths; the merged one is the sum of the two; angles kept
    assert fin["s1"].length_mm == raw["s1"].length_mm and fin["mcp"].length_mm == raw["mcp"].length_mm
    np.testing.assert_allclose(fin["pip+dip"].length_mm, (56 + 38) / om, rtol=1e-14)
    assert fin["pip+dip"].bend_deg == 94.0 and fin["pip+dip"].joints == ("PIP", "DIP")
    assert sum(s.bend_deg for s in lay.segments) == sum(ang)
    # the receivers got the closure, the tip lands exactly on the skeleton's
    assert set(lay.closure_mm) == {"s2", "s4"}
    for k, d in lay.closure_mm.items():
        np.testing.assert_allclose(fin[k].length_mm, raw[k].length_mm + d, rtol=1e-14)
    assert lay.tip_error_mm < 1e-10
    np.testing.assert_allclose(gl.actuator_curve(lay.segments, 400)[0][-1], lay.target_tip_mm, atol=1e-10)
    assert all(s.length_mm >= 8.0 for s in lay.segments if s.kind == "straight")


def test_without_drops_the_tip_offset_is_the_arc_versus_corner_offset():
    ang, links = [40.0, 30.0], [60.0, 40.0, 30.0]
    lay = gl.layout(links, ang, ("A", "B"), 2.0, 8.0)
    assert not lay.dropped and not lay.closure_mm
    assert [s.length_mm for s in lay.segments] == [s.length_mm for s in lay.raw]
    Lb = np.array(ang) / 2.0
    h = gl.SIGN * np.deg2rad(np.array([20.0, 40.0 + 15.0]))
    pred = gl.corner_offset(Lb, ang, h)
    np.testing.assert_allclose(lay.tip_mm - lay.target_tip_mm, pred, atol=1e-12)
    assert lay.tip_error_mm > 0.1  # real, reported


def test_geometry_straight_chain_and_arc():
    seg = (gl.Segment("straight", "s", 10.0, 0.0, ()), gl.Segment("bending", "b", np.pi * 5.0, 90.0, ()))
    pts, starts = gl.actuator_curve(seg, 64)
    # radius 5 pi / (pi/2) = 10: a clockwise quarter circle about (10, -10) from (10, 0) to (20, -10)
    np.testing.assert_allclose(pts[-1], [20.0, -10.0], atol=1e-12)
    np.testing.assert_allclose(np.hypot(pts[1:, 0] - 10.0, pts[1:, 1] + 10.0), 10.0, rtol=1e-13)
    assert starts == [0, 1]
    sk = gl.skeleton_points([10.0, 10.0], [90.0])
    np.testing.assert_allclose(sk[-1], [10.0, -10.0], atol=1e-12)


def test_dropped_first_segment_has_one_receiver():
    lay = gl.layout([5.0, 40.0, 30.0], [40.0, 30.0], ("A", "B"), 2.0, 8.0)
    assert lay.segments[0].kind == "bending" and [d.name for d in lay.dropped] == ["s1"]
    assert list(lay.closure_mm) == ["s2"]  # a single direction cannot close a 2-D offset: it is reported


def test_spec_is_frozen():
    spec = glove_file.load(FILE)
    with pytest.raises(dataclasses.FrozenInstanceError):
        spec.pressure_limit_kpa = 1.0


def test_glove_uses_only_the_shared_tools():
    # the textile only through its public contract, the one bracketed root, the one atomic JSON writer
    import pathlib

    import softjax.glove

    src = {p.name: p.read_text() for p in pathlib.Path(softjax.glove.__file__).parent.glob("*.py")}
    every = "\n".join(src.values())
    assert "softjax.textile.model" not in every and "pressure_residual" not in every
    assert "def _bracketed_root" not in every
    assert "from softjax.core.roots import bracketed_root" in src["designer.py"]
    assert "json.dump" not in every and "import json" not in every
    cli = (pathlib.Path(softjax.glove.__file__).parents[1] / "cli" / "glove.py").read_text()
    assert "write_json" in cli and "json.dump" not in cli


def test_source_requirement_set_replaces_only_its_keys():
    base, src = glove_file.load(FILE), glove_file.load(FILE, requirements="source")
    assert base.requirement_set == "default" and base.bending_length_rule == "fixed"
    assert base.bend_per_length_deg_per_mm is None and base.width_samples == 41
    assert src.requirement_set == "source" and src.bending_length_rule == "source"
    assert src.bend_per_length_deg_per_mm == 2.07 and src.pressure_limit_kpa == 240.0
    assert src.balloon_margin == 1.0 and base.balloon_margin == 0.95
    prov = src.requirement_provenance
    assert "Connolly (2018) appendix B.5" in prov and "2.07" in prov
    # the keys the set does not give are the [requirements] ones
    for k in ("width_range_mm", "min_straight_length_mm", "shared_width", "fingers", "thumb_length_mm"):
        assert getattr(src, k) == getattr(base, k), k
    # rule "source": the requirement is the given bend, the governing joint the largest angle
    from softjax.glove.design import required_bend

    idx = src.fingers[0]
    assert required_bend(idx, "source", 2.07) == (2.07, "PIP")
    assert required_bend(idx) == (56.0 / 30.0, "PIP")


def test_per_joint_max_bending_lengths(tmp_path):
    from softjax.glove.design import required_bend

    # the longest MCP segment the hand leaves room for, per joint: the governing joint moves to the MCP
    links = "link_lengths_mm = [89.0, 46.0, 27.0, 26.0]"
    text = GOOD.replace(links, links + "\nmax_bending_lengths_mm = [20.0, 30.0, 25.0]")
    spec = glove_file.load(_write(tmp_path, text))
    idx = spec.fingers[0]
    assert idx.max_bending_lengths_mm == (20.0, 30.0, 25.0) and idx.max_bending_length_mm == 30.0
    assert required_bend(idx) == (52.0 / 20.0, "MCP")
    assert spec.fingers[1].max_bending_lengths_mm == (30.0,) * 3  # the glove-wide default
    bad = {"max_bending_lengths_mm = [20.0, 30.0]": "has 2 lengths; 3 joints need 3",
           "max_bending_lengths_mm = [20.0, 0.0, 25.0]": "max_bending_lengths_mm[1]",
           "max_bending_lengths_mm = [20.0, 30.0, 25.0]\nmax_bending_length_mm = 25.0": "both given"}
    for line, part in bad.items():
        p = _write(tmp_path, GOOD.replace("link_lengths_mm = [89.0, 46.0, 27.0, 26.0]",
                                          "link_lengths_mm = [89.0, 46.0, 27.0, 26.0]\n" + line))
        with pytest.raises(DesignFileError) as exc:
            glove_file.load(p)
        msg = str(exc.value)
        assert str(p) in msg and "fingers.index.max_bending_lengths_mm" in msg and part in msg, msg


@pytest.mark.parametrize("old,new,name,key,part", [
    ('bending_length_rule = "source"', 'bending_length_rule = "guess"', "source",
     "requirement_sets.source.bending_length_rule", "allowed: fixed, source"),
    ("bend_per_length_deg_per_mm = 2.07\n", "", "source",
     "requirement_sets.source.bend_per_length_deg_per_mm", "is missing"),
    ("bend_per_length_deg_per_mm = 2.07", "bend_per_length_deg_per_mm = -2.07", "source",
     "requirement_sets.source.bend_per_length_deg_per_mm", "-2.07"),
    ("bend_per_length_deg_per_mm = 2.07", "bend_per_length_rad_per_mm = 0.036", "source",
     "requirement_sets.source.bend_per_length_rad_per_mm", "unknown key"),
    ("balloon_margin = 1.0\n", "balloon_margin = 1.5\n", "source", "requirement_sets.source.balloon_margin",
     "1.5"),
    ("shared_width = true", "shared_width = true\nbend_per_length_deg_per_mm = 2.0", "default",
     "requirements.bend_per_length_deg_per_mm", "only used with"),
    ("shared_width = true", "shared_width = true\nwidth_samples = 2", "default", "requirements.width_samples",
     "2"),
    ("max_bending_length_mm = 30.0\n", "", "default", "requirements.max_bending_length_mm", "is missing"),
])
def test_bad_requirement_sets_name_the_file_and_the_key(tmp_path, old, new, name, key, part):
    assert old in GOOD
    p = _write(tmp_path, GOOD.replace(old, new, 1))
    with pytest.raises(DesignFileError) as exc:
        glove_file.load(p, requirements=name)
    msg = str(exc.value)
    assert str(p) in msg and key in msg and part in msg, msg


def test_unknown_requirement_set_lists_the_available_ones():
    with pytest.raises(DesignFileError) as exc:
        glove_file.load(FILE, requirements="nosuch")
    msg = str(exc.value)
    assert FILE in msg and "'nosuch'" in msg and "default, source" in msg
    # rule "source" needs no fixed maximum: without max_bending_length_mm the file still loads
    spec = glove_file.load(FILE, requirements="source")
    assert spec.bending_length_rule == "source"
