"""recipe.json as a build sheet: geometry, fibre counts, positions on the mandrel, fabrication rounding
and the rounded recipe re-evaluated; per-segment elastomers; the source's bending-length rule; the
fabrication drawing (docs/physics.md sections 2.1, 3.1, 5.1, 5.3)."""

from __future__ import annotations

import dataclasses
import json
import math

import jax.numpy as jnp
import numpy as np
import pytest

import softjax
from softjax.actuator import designfile, fabrication
from softjax.actuator.problem import Problem, Targets, source_bending_length, with_length_rule
from softjax.actuator.run import evaluate_rounded
from softjax.actuator.segments import (
    Actuator,
    ElastomerModels,
    Materials,
    SegmentSpec,
    elastomer_mu_kpa,
    responses,
    segment_modulus_kpa,
)
from softjax.core import units
from softjax.core.errors import DesignFileError
from softjax.io.jsonio import write_json
from softjax.plots import drawing
from softjax.reports import recipe as recipe_report

FILE = "designs/index_finger.toml"


@pytest.fixture(scope="module")
def finger():
    """A short design of the index finger (one start), its rounded re-evaluation and its recipe."""
    pb, ev, sim, res = softjax.actuator.design_file(FILE, starts=1, max_iter=60)
    df = designfile.load(FILE)
    rounded = evaluate_rounded(pb, ev, df.fabrication)
    rec = recipe_report.build(pb, df, ev, sim, res, "default", softjax.__version__, 0.0, rounded=rounded)
    return pb, ev, sim, res, df, rounded, rec


def test_positions_on_the_mandrel_add_up_to_the_lengths_plus_allowances(finger):
    pb, ev, sim, res, df, rounded, _ = finger
    fab = fabrication.Fabrication(base_allowance_mm=7.5, tip_allowance_mm=4.0)
    rec = recipe_report.build(pb, dataclasses.replace(df, fabrication=fab), ev, sim, res, "default", "t",
                              0.0, rounded=rounded)
    segs = rec["segments"]
    L = np.array([s["initial_length_mm"] for s in segs])
    Lr = np.array([s["rounded"]["initial_length_mm"] for s in segs])
    for key, lengths, total in (("", L, "length_mm"), ("rounded", Lr, "length_rounded_mm")):
        blocks = [s[key] if key else s for s in segs]
        starts = np.array([b["start_mm"] for b in blocks])
        ends = np.array([b["end_mm"] for b in blocks])
        assert starts[0] == 7.5
        np.testing.assert_allclose(starts, 7.5 + np.concatenate([[0.0], np.cumsum(lengths)[:-1]]), atol=1e-9)
        np.testing.assert_allclose(ends - starts, lengths, atol=1e-9)
        np.testing.assert_allclose(starts[1:], ends[:-1], atol=1e-12)  # no gaps, no overlaps
        np.testing.assert_allclose(rec["mandrel"][total], 7.5 + lengths.sum() + 4.0, atol=1e-9)


def test_rounded_values_lie_within_half_a_step_of_the_exact_ones(finger):
    *_, rec = finger
    dens = rec["geometry"]["fibre_density"]
    for s in rec["segments"]:
        r = s["rounded"]
        assert abs(r["initial_length_mm"] - s["initial_length_mm"]) <= 0.25 + 1e-12
        assert r["initial_length_mm"] / 0.5 == round(r["initial_length_mm"] / 0.5)
        for a, ar in zip(s["fibre_angles_deg"], r["fibre_angles_deg"]):
            assert abs(ar - a) <= 0.5 + 1e-12 and ar == round(ar)
        # whole fibres of the rounded angle, within half a fibre of the continuous count there
        n = dens * abs(math.sin(math.radians(r["fibre_angles_deg"][0])))
        assert isinstance(r["fibres_per_family"], int) and r["fibres_per_family"] == round(n)
        assert abs(r["fibres_per_family"] - n) <= 0.5
        # the design's own (continuous) count: 13 sin|alpha|
        a = math.radians(s["fibre_angles_deg"][0])
        assert s["fibres_per_family"] == pytest.approx(dens * abs(math.sin(a)))
        # pitch of one fibre on the fibre-layer radius: 2 pi R tan(alpha)
        R = rec["geometry"]["outer_radius_mm"]
        assert s["helix_pitch_mm"] == pytest.approx(2 * math.pi * R * math.tan(a))
    g = rec["geometry"]
    assert (g["inner_radius_mm"], g["wall_mm"], g["fibre_layer_mm"]) == (6.35, 2.0, 8.89e-4)
    assert g["fibre_counts"] == "continuous"


def test_strain_limiting_layer_and_elastomer_of_the_bending_segments(finger):
    *_, rec = finger
    for s in rec["segments"]:
        if s["type"] == "bending":
            lay = s["strain_limiting_layer"]
            assert lay["side"] == "bottom" and lay["phi_range_deg"] == [-90.0, 90.0]
            assert lay["neutral_axis_offset_mm"] == pytest.approx(6.35 * math.cos(math.radians(35.0)))
            assert s["elastomer"] == "Dragon Skin 10" and s["modulus_kpa"] == 78.0
        else:
            assert s["strain_limiting_layer"] is None and s["modulus_kpa"] == 85.0


def test_rounded_recipe_is_the_forward_model_of_the_rounded_values(finger):
    pb, ev, sim, res, df, rounded, rec = finger
    rr = rec["rounded_recipe"]
    assert rr["evaluated"] and rr["fibre_counts"] == "whole"
    assert rr["all_states_ok"] is True and rr["not_ok"] == []
    pr, ev_r, sim_r = rounded
    # the rounded design as built: rounded angles and lengths, no projection, the same pressures
    np.testing.assert_allclose(np.degrees(ev_r.alpha),
                               [s["rounded"]["fibre_angles_deg"][0] for s in rec["segments"]])
    np.testing.assert_allclose(ev_r.l0, [s["rounded"]["initial_length_mm"] for s in rec["segments"]])
    np.testing.assert_allclose(ev_r.pressures, ev.pressures)
    # its models use whole fibres: density * sin|alpha| is a whole number for every rounded angle
    for a in ev_r.alpha:
        p = pr.models._params("extending", jnp.asarray(a))
        n = float(p.density) * abs(math.sin(float(a)))
        assert n == pytest.approx(round(13.0 * abs(math.sin(float(a)))), abs=1e-9)
    mx = rr["max_abs_error"]
    assert mx["exact"]["link_mm"] == pytest.approx(rec["max_abs_error"]["link_mm"])
    # rounding (0.5 mm, 1 deg, whole fibres) moves the answer, but the finger stays within 0.5 mm / 1 deg
    assert mx["rounded"]["link_mm"] != mx["exact"]["link_mm"]
    assert mx["rounded"]["link_mm"] < 0.5 and mx["rounded"]["bend_deg"] < 1.0
    assert mx["change"]["bend_deg"] == pytest.approx(mx["rounded"]["bend_deg"] - mx["exact"]["bend_deg"])
    text = json.dumps(rec, allow_nan=False)  # no NaN anywhere
    assert "rounded_recipe" in text


def test_the_recipe_blocks_are_built_from_the_typed_fabrication_results(finger):
    """fabrication.fabricated and fabrication.rounded_check are the numbers behind recipe.json's rounded
    values and its rounded_recipe block; recipe_report only turns them into the document."""
    pb, ev, sim, res, df, rounded, rec = finger
    fx = fabrication.fabricated(pb, ev, df.fabrication)
    assert isinstance(fx, fabrication.Fabricated)
    segs = rec["segments"]
    assert [s["rounded"]["initial_length_mm"] for s in segs] == fx.length_rounded_mm.tolist()
    assert [s["rounded"]["start_mm"] for s in segs] == fx.start_rounded_mm.tolist()
    assert [s["rounded"]["fibres_per_family"] for s in segs] == fx.fibres_rounded.tolist()
    assert rec["mandrel"]["length_rounded_mm"] == fx.total_rounded_mm
    chk = fabrication.rounded_check(pb, sim, rounded)
    rr = rec["rounded_recipe"]
    assert rr["all_states_ok"] is chk.all_states_ok and rr["pressures_kpa"] == list(chk.pressures_kpa)
    assert rr["max_abs_error"] == {"exact": chk.exact.as_dict(), "rounded": chk.rounded.as_dict(),
                                   "change": chk.change.as_dict(),
                                   "configurations": list(chk.configurations)}


def test_a_state_that_is_not_ok_is_reported_not_used(finger):
    pb, ev, sim, res, df, (pr, ev_r, sim_r), rec = finger
    feas = np.array(sim_r.feasible, bool)
    feas[2, 3] = False  # pretend the pip segment has no answer at the third pressure
    blk = recipe_report.rounded_block(pb, sim, (pr, ev_r, sim_r._replace(feasible=feas)))
    assert blk["all_states_ok"] is False
    assert blk["not_ok"] == [{"configuration": 2, "pressure_kpa": pytest.approx(sim_r.pressures_kpa[2]),
                              "segments": ["pip"]}]
    c = blk["configurations"][2]
    assert c["predicted"] is None and c["error"] is None and "pip" in c["reason"]
    assert blk["max_abs_error"]["configurations"] == [0, 1, 3]


def test_whole_fibre_design_winds_whole_fibres(finger, tmp_path, monkeypatch):
    pb, ev, sim, res, df, rounded, _ = finger
    # design_file(whole_fibres=True) designs with whole-fibre models (the run itself is not repeated)
    seen = {}

    def fake_design(df_, models, *a, **k):
        seen["df"], seen["models"] = df_, models
        return "ran"

    monkeypatch.setattr("softjax.actuator.run.design", fake_design)
    assert softjax.actuator.design_file(FILE, whole_fibres=True) == "ran"
    assert seen["df"].actuator.materials.whole_fibres and seen["models"].materials.whole_fibres
    # the whole-fibre models wind n = round(13 sin|alpha|) fibres per family: density = n / sin|alpha|
    for a_deg in (5.0, 6.01, 39.99, 50.0):
        a = jnp.radians(a_deg)
        for kind in ("bending", "extending", "twisting"):
            d = float(seen["models"]._params(kind, a).density)
            assert d * math.sin(float(a)) == pytest.approx(round(13.0 * math.sin(float(a))), abs=1e-9)
    # its recipe reports those whole counts, as integers
    dfw = df.with_whole_fibres()
    pbw = dataclasses.replace(pb, actuator=dfw.actuator)
    rec = recipe_report.build(pbw, dfw, ev, sim, res, "default", "t", 0.0)
    assert rec["geometry"]["fibre_counts"] == "whole"
    for s in rec["segments"]:
        n = s["fibres_per_family"]
        assert isinstance(n, int) and n == round(13.0 * abs(math.sin(math.radians(s["fibre_angles_deg"][0]))))
    assert [s["fibres_per_family"] for s in rec["segments"]] == [8, 1, 10, 1, 1, 10]
    assert rec["rounded_recipe"]["evaluated"] is False  # not asked for here
    write_json(rec, tmp_path / "recipe.json")


def test_stiffer_elastomer_bends_less_at_the_same_pressure():
    mats = Materials()
    soft = SegmentSpec("bending", "b1")
    stiff = SegmentSpec("bending", "b2", elastomer="Smooth-Sil 950")
    assert segment_modulus_kpa(mats, soft) == 78.0
    # the fitted correction mu_bar / mu of the actuator's elastomer carries over: 78 * 680 / 85 kPa
    assert segment_modulus_kpa(mats, stiff) == pytest.approx(78.0 * 680.0 / 85.0)
    assert elastomer_mu_kpa("Smooth-Sil 950") == pytest.approx(680.0)
    assert segment_modulus_kpa(mats, SegmentSpec("bending", "b3", bending_mu_kpa=500.0)) == 500.0
    assert segment_modulus_kpa(mats, SegmentSpec("extending", "e", elastomer="Smooth-Sil 950")) == 680.0
    act = Actuator((soft, stiff), mats)  # bending segments only: one (fast) bending solve is compiled
    models = ElastomerModels(mats)
    np.testing.assert_allclose(models.segment_moduli(act), units.kpa_to_mpa(np.array([78.0, 624.0])))
    alpha = jnp.radians(jnp.array([5.0, 5.0]))
    for p_kpa in (20.0, 60.0):
        r = responses(models, act, alpha, units.kpa_to_mpa(p_kpa))
        assert bool(np.all(r.feasible))
        k_soft, k_stiff = float(r.kappa[0]), float(r.kappa[1])
        assert 0.0 < k_stiff < 0.5 * k_soft  # eight times the modulus: far less bend
        # the default-materials segment is unchanged by the per-segment machinery
        ref = models.respond("bending", alpha[0], units.kpa_to_mpa(p_kpa))
        assert k_soft == pytest.approx(float(ref.kappa), rel=1e-10)
    assert models.segment_moduli(Actuator((soft,), mats)) is None  # nothing to vmap


def _with(tmp_path, old, new):
    text = open(FILE).read()
    assert old in text
    p = tmp_path / "d.toml"
    p.write_text(text.replace(old, new, 1))
    return p


def test_segment_elastomer_is_read_and_validated(tmp_path):
    seg = 'name = "pip"\n'
    df = designfile.load(_with(tmp_path, seg, seg + 'elastomer = "smooth-sil 950"\n'))
    pip = [s for s in df.actuator.segments if s.name == "pip"][0]
    assert pip.elastomer == "Smooth-Sil 950"  # the library's spelling
    with pytest.raises(DesignFileError) as e:
        designfile.load(_with(tmp_path, seg, seg + 'elastomer = "Ecoflex 30"\n'))
    msg = str(e.value)
    for needle in ("d.toml", "segments[3].elastomer", "Ecoflex 30", "Dragon Skin 10", "Smooth-Sil 950"):
        assert needle in msg, msg
    with pytest.raises(DesignFileError, match=r"segments\[3\].elastomer.*Kevlar"):
        designfile.load(_with(tmp_path, seg, seg + 'elastomer = "Kevlar fibre"\n'))
    with pytest.raises(DesignFileError, match=r"segments\[0\].bending_mu_kpa.*only a bending segment"):
        designfile.load(_with(tmp_path, 'name = "ext1"\n', 'name = "ext1"\nbending_mu_kpa = 500\n'))


def test_fabrication_and_whole_fibre_keys(tmp_path):
    df = designfile.load(FILE)
    assert df.fabrication == fabrication.Fabrication(0.5, 1.0, 0.0, 0.0)
    assert df.actuator.materials.whole_fibres is False
    p = _with(tmp_path, "phi_bar_deg = 35.0\n", "phi_bar_deg = 35.0\nwhole_fibres = true\n")
    assert designfile.load(p).actuator.materials.whole_fibres is True
    with pytest.raises(DesignFileError, match=r"fabrication.length_step_mm"):
        designfile.load(_with(tmp_path, "length_step_mm = 0.5", "length_step_mm = -1"))


def test_source_bending_length_rule(tmp_path):
    df = designfile.load(_with(tmp_path, 'pressure_kpa = [0.0, 80.0]\n',
                               'pressure_kpa = [0.0, 80.0]\nbending_length_rule = "source"\n'))
    assert df.bounds.bending_length_rule == "source"
    models = ElastomerModels(df.actuator.materials)
    pb = df.problem(models)
    rule = pb.length_rule
    psi = float(np.max(np.abs(df.targets["default"].bends_deg)))
    assert rule.largest_bend_deg == psi == 93.16
    k = models.respond("bending", jnp.radians(5.0), units.kpa_to_mpa(80.0))
    kap = float(np.degrees(k.kappa))
    assert rule.bend_per_length_deg_per_mm == pytest.approx((kap,) * 3)
    # rounded up to a whole mm: long enough for the largest bend at the pressure limit, not a mm more
    for L in rule.max_length_mm:
        assert L == math.ceil(psi / kap - 1e-9) and L * kap >= psi - 1e-9 > (L - 1) * kap
    # the published pip (28 mm at +-5 deg) reaches its 93.16 deg at 80 kPa: the rule gives 28 mm
    assert rule.max_length_mm == (28.0, 28.0, 28.0)
    hi = {v.segment: v.hi for v in pb.variables if v.kind == "length"}
    assert sorted(hi.values()) == [28.0, 28.0, 28.0]
    assert with_length_rule(pb) is pb  # applied once
    with pytest.raises(DesignFileError, match=r"bounds.bending_length_rule"):
        designfile.load(_with(tmp_path, 'pressure_kpa = [0.0, 80.0]\n',
                              'pressure_kpa = [0.0, 80.0]\nbending_length_rule = "longest"\n'))


def test_source_rule_below_the_lower_bound_is_refused():
    models = ElastomerModels()
    act = Actuator((SegmentSpec("extending", "e"), SegmentSpec("bending", "b")))
    t = Targets(((50.0, 20.0),), ((5.0,),))
    from softjax.actuator.problem import Bounds

    b = Bounds(bending_length_rule="source")
    rule = source_bending_length(models, act, Targets(((50.0, 20.0),), ((40.0,),)), b)
    assert rule.segments == ("b",) and rule.max_length_mm[0] > 10.0
    with pytest.raises(ValueError, match=r"bending_length_rule.*not above the lower bound"):
        with_length_rule(Problem(act, t, b, models=models))


def test_fabrication_drawing_shows_every_wound_fibre(finger, tmp_path):
    from softjax.plots import use_agg

    use_agg()
    import matplotlib.pyplot as plt

    *_, rec = finger
    fig = drawing.figure(rec)
    ax = fig.axes[0]
    fibre_lines = [ln for ln in ax.lines if ln.get_color() in (drawing.C_PLUS, drawing.C_MINUS)]
    expected = sum(s["fibre_families"] * s["rounded"]["fibres_per_family"] for s in rec["segments"])
    assert len(fibre_lines) == expected
    # drawn to scale at the actual angle: the +alpha fibre of ext1 advances 2 pi Ro tan(alpha) per turn
    x, y = drawing.helix_front(0.0, 100.0, 8.35, 40.0, 0.0)
    crossings = x[1:][(y[:-1] < 0) & (y[1:] >= 0)]
    assert np.diff(crossings) == pytest.approx(2 * math.pi * 8.35 * math.tan(math.radians(40.0)), abs=0.1)
    assert "index finger" in ax.get_title() and "mm" in ax.get_title()
    plt.close(fig)
    paths = drawing.save(rec, tmp_path)
    assert [p.name for p in paths] == ["fabrication.png", "fabrication.svg"]
    assert paths[0].read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert "<svg" in paths[1].read_text()[:2000]


def test_fabrication_drawing_mandrel_legend_and_notes(finger):
    """The mandrel is drawn at the recipe's length (allowances included, nothing past the ends), the
    strain-limited half is named with its material, and the legend and the note box do not overlap."""
    from matplotlib.patches import Rectangle

    from softjax.plots import use_agg

    use_agg()
    import matplotlib.pyplot as plt

    *_, rec = finger
    fig = drawing.figure(rec)
    try:
        ax = fig.axes[0]
        total = rec["mandrel"]["length_rounded_mm"]
        mandrel = [p for p in ax.patches if isinstance(p, Rectangle) and "mandrel" in str(p.get_label())]
        assert len(mandrel) == 1
        assert mandrel[0].get_x() == 0.0 and mandrel[0].get_width() == pytest.approx(total, abs=1e-12)
        labels = [t.get_text() for t in ax.get_legend().get_texts()]
        limited = [t for t in labels if t.startswith("strain-limited half")]
        sl = next(s["strain_limiting_layer"] for s in rec["segments"] if s["type"] == "bending")
        assert limited and sl["elastomer"] in limited[0] and f"{sl['modulus_kpa']:g} kPa" in limited[0]
        r = fig.canvas.get_renderer()
        legend_box = ax.get_legend().get_window_extent(r)
        notes = [t for t in ax.texts if t.get_text().startswith("Ri ")]
        assert len(notes) == 1
        note_box = notes[0].get_bbox_patch().get_window_extent(r)
        assert not legend_box.overlaps(note_box)
    finally:
        plt.close(fig)
