"""The design figures draw the target as what it is and label everything: a design on its targets
coincides with them in the figure, a miss shows; every drawn series is in the legend; axes carry units;
joints and links by name; one side view for a planar design, side and top views for one that twists.
Analytic stand-in models (tests/_design_mock.py): no equilibrium solves, fast."""

import dataclasses
import types

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402
from _design_mock import MockModels  # noqa: E402

from softjax.actuator import (
    chain,  # noqa: E402
    targets,
)
from softjax.actuator.problem import Targets  # noqa: E402
from softjax.actuator.segments import Actuator, SegmentSpec  # noqa: E402
from softjax.plots import recipe as recipe_figures

S = SegmentSpec
INDEX = Actuator((
    S("extending", "ext1", 5, 70, None, None, 40, 70), S("bending", "mcp", 5, 22, None, None, 6, 22),
    S("extending", "ext2", 5, 22, None, None, 50, 22), S("bending", "pip", 5, 28, None, None, 5, 28),
    S("bending", "dip", 5, 15, None, None, 5, 15), S("extending", "ext3", 5, 15, None, None, 50, 15)))
THUMB = Actuator((
    S("twisting", "twist", 5, 25, None, None, 5, 25), S("bending", "cmc", 5, 15, None, None, 5, 15),
    S("extending", "ext1", 5, 20, None, None, 41, 20), S("bending", "mcp", 5, 30, None, None, 5, 30),
    S("extending", "ext2", 5, 8, None, None, 50, 8)), first_link="first_joint")
P_KPA = np.array([10.0, 20.0, 30.0, 40.0])


def _case(act, twist):
    a, L = targets.published(act)
    sim = targets.simulate(MockModels(), act, a, L, P_KPA)
    t = Targets(tuple(map(tuple, sim.links_mm)), tuple(map(tuple, sim.bends_deg)),
                tuple(map(tuple, sim.twists_deg)) if twist else None, tuple(P_KPA))
    return types.SimpleNamespace(actuator=act, targets=t), sim


@pytest.fixture(scope="module")
def index():
    return _case(INDEX, False)


@pytest.fixture(scope="module")
def thumb():
    return _case(THUMB, True)


@pytest.fixture(scope="module")
def figs(index, thumb):
    out = {"index": dict(recipe_figures.figures(*index, title="index")),
           "thumb": dict(recipe_figures.figures(*thumb))}
    yield out
    for d in out.values():
        for f in d.values():
            plt.close(f)


def _legend_items(fig):
    items = []
    for ax in fig.axes:
        lg = ax.get_legend()
        if lg is not None:
            items += list(zip((t.get_text() for t in lg.get_texts()), lg.legend_handles))
    for lg in fig.legends:
        items += list(zip((t.get_text() for t in lg.get_texts()), lg.legend_handles))
    return items


def _data_axes(fig):
    return [ax for ax in fig.axes if ax.get_lines() or ax.patches]  # not the legend column


@pytest.mark.parametrize("first_link", ["base", "first_joint"])
def test_the_measured_target_walk_is_the_design_walk_when_the_measures_agree(first_link):
    act = dataclasses.replace(THUMB, first_link=first_link)
    rng = np.random.default_rng(1)
    k = np.array(act.kinds)
    ell = rng.uniform(5, 30, k.size)
    psi = np.where(k == "bending", rng.uniform(0.2, 1.2, k.size), 0.0)
    th = np.where(k != "bending", rng.uniform(-0.6, 0.6, k.size), 0.0)
    m = chain.measures(act, ell, psi, th)
    line, joints = chain.measured_line(act, ell, m.links, np.degrees(m.bends), np.degrees(m.twists))
    np.testing.assert_allclose(joints, chain.forward(act, ell, psi, th).joints, atol=1e-9)
    np.testing.assert_allclose(line[-1], chain.polyline(act, ell, psi, th)[-1], atol=1e-9)


def test_a_design_on_its_targets_coincides_and_a_miss_shows(index, thumb):
    for pb, sim in (index, thumb):
        for d in recipe_figures.configuration_lines(pb, sim):
            np.testing.assert_allclose(d["target_joints"], d["design_joints"], atol=1e-6)  # mm
            np.testing.assert_allclose(d["target_line"][-1], d["design_line"][-1], atol=1e-6)
    pb, sim = index
    t = pb.targets
    links = np.asarray(t.links_mm).copy()
    links[:, 1] += 3.0  # the MCP-PIP link 3 mm longer than the design's
    missed = types.SimpleNamespace(actuator=pb.actuator, targets=dataclasses.replace(t, links_mm=links))
    for d in recipe_figures.configuration_lines(missed, sim):
        gap = np.linalg.norm(d["target_joints"] - d["design_joints"], axis=1)
        assert gap[0] < 1e-6 and np.all(gap[1:] > 1.0)  # PIP and DIP visibly off, MCP in place


def test_every_drawn_series_is_in_the_legend(figs):
    for case in figs.values():
        for name in ("configurations_2d.png", "configurations_3d.png"):
            fig = case[name]
            items = _legend_items(fig)
            labels = {text for text, _ in items}
            colors = {matplotlib.colors.to_hex(h.get_color()) for _, h in items if hasattr(h, "get_color")}
            drawn = [ln for ax in _data_axes(fig) for ln in ax.get_lines()]
            assert drawn
            for ln in drawn:
                assert ln.get_gid() in labels, (name, ln.get_gid())
                assert matplotlib.colors.to_hex(ln.get_color()) in colors
            assert {recipe_figures.DESIGN_LINE, recipe_figures.TARGET_LINE, recipe_figures.TARGET_JOINT,
                    recipe_figures.DESIGN_JOINT, recipe_figures.BASE} <= labels
            for p in P_KPA:
                assert any(f"P = {p:.1f} kPa" in text for text in labels)
        fig = case["errors.png"]
        labels = {text for text, _ in _legend_items(fig)}
        for ax in _data_axes(fig):
            bars = ax.containers  # one bar series per configuration, each in the legend
            assert len(bars) == len(P_KPA) and {b.get_label() for b in bars} <= labels
            assert sum(len(b.patches) for b in bars) == len(ax.patches)


def test_axes_have_units_and_joints_and_links_have_names(figs):
    for case in figs.values():
        for name, fig in case.items():
            for ax in _data_axes(fig):
                labs = [ax.get_xlabel(), ax.get_ylabel()]
                labs += [ax.get_zlabel()] if hasattr(ax, "get_zlabel") else []
                for lab in labs:
                    if name == "errors.png" and lab in ("link", "joint"):
                        continue  # a category axis: names, no unit
                    assert lab.endswith(("(mm)", "(deg)")), (name, lab)
    err = figs["index"]["errors.png"]
    ticks = [[t.get_text() for t in ax.get_xticklabels()] for ax in _data_axes(err)]
    assert ticks == [["base–MCP", "MCP–PIP", "PIP–DIP", "DIP–tip"], ["MCP", "PIP", "DIP"]]
    texts = [t.get_text() for ax in figs["index"]["configurations_2d.png"].axes for t in ax.texts]
    assert {"MCP", "PIP", "DIP"} <= set(texts)
    assert [ax.get_ylabel() for ax in _data_axes(figs["thumb"]["errors.png"])][-1].startswith("twist")


def test_views_follow_the_motion(figs):
    assert len(_data_axes(figs["index"]["configurations_2d.png"])) == 1  # planar: one side view
    thumb = [ax.get_ylabel() for ax in _data_axes(figs["thumb"]["configurations_2d.png"])]
    assert thumb == ["z (mm)", "y (mm)"]  # twist: side and top views


def test_errors_figure_names_the_exact_design_and_the_rounded_recipe(index):
    """What is built is the rounded recipe: errors.png draws its errors (diamonds) beside the exact
    design's bars, each labelled, with both largest errors in the titles and the caption."""
    pb, sim = index
    off = sim._replace(links_mm=sim.links_mm + 0.02, bends_deg=sim.bends_deg - 0.3)
    out = dict(recipe_figures.figures(pb, sim, title="index", rounded=off))
    try:
        fig = out["errors.png"]
        link_ax, bend_ax = _data_axes(fig)[:2]
        for ax, e in ((link_ax, off.links_mm - np.asarray(pb.targets.links_mm)),
                      (bend_ax, off.bends_deg - np.asarray(pb.targets.bends_deg))):
            marks = [ln for ln in ax.get_lines() if ln.get_marker() == "D"]
            assert len(marks) == pb.targets.n  # one series of diamonds per configuration
            for c, ln in enumerate(marks):
                np.testing.assert_allclose(ln.get_ydata(), e[c], rtol=1e-12)
            assert "exact" in ax.get_title() and "rounded recipe" in ax.get_title()
        assert "0.02 mm" in link_ax.get_title() and "0.3°" in bend_ax.get_title()
        labels = [t for t, _ in _legend_items(fig)]
        assert "rounded recipe, as built" in labels and any("exact design" in t for t in labels)
        from matplotlib.offsetbox import AnchoredText

        f2 = out["configurations_2d.png"]
        boxes = [a for ax in f2.axes for a in ax.artists if isinstance(a, AnchoredText)]
        text = " ".join(b.txt.get_text() for b in boxes)
        assert "exact design:" in text and "rounded recipe (as built):" in text
    finally:
        for f in out.values():
            plt.close(f)


def test_joints_sharing_one_twist_get_one_twist_group(figs, thumb):
    """The thumb twists only before its first joint, so every joint carries the same twist: errors.png
    draws one twist group naming all the joints, not identical copies; bends keep one group per joint."""
    pb, sim = thumb
    tw = np.asarray(pb.targets.twists_deg)
    assert np.allclose(tw, tw[:, :1]) and np.allclose(sim.twists_deg, sim.twists_deg[:, :1])
    axes = _data_axes(figs["thumb"]["errors.png"])
    bend_ax, twist_ax = axes[1], axes[2]
    ticks = [t.get_text() for t in twist_ax.get_xticklabels()]
    assert len(ticks) == 1 and all(n in ticks[0] for n in ("CMC", "MCP")) and " = " in ticks[0]
    assert len(twist_ax.patches) == pb.targets.n  # one bar per configuration
    heights = sorted(p.get_height() for p in twist_ax.patches)
    np.testing.assert_allclose(heights, np.sort(sim.twists_deg[:, 0] - tw[:, 0]), atol=1e-12)
    assert len(bend_ax.get_xticklabels()) == np.shape(pb.targets.bends_deg)[1]
