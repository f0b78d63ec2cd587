"""Map figures are honest: every series is in the legend, every axis names its unit, masked cells are
drawn outside the colour scale (their own hatched artists, one legend entry per cause present), no
contour line runs through them, and the colour bar spans the answered cells only. Synthetic results
(no solve) keep these fast; one small CLI run checks the progress lines."""

import io
import re

import numpy as np
import pytest

from softjax import plots
from softjax.maps import sweeps
from softjax.plots import maps as pmaps
from softjax.plots import style

plots.use_agg()
UNIT = re.compile(r"\([^()]+\)$")  # "name (unit)"; "(-)" for a dimensionless quantity


def result(kinds=("beyond_limit", "not_converged", "inadmissible"), name="lambda_z"):
    """alpha x pressure map with a known region of each mask cause, and a huge value in every masked
    cell's raw output (it must never reach the colour scale)."""
    x, y = np.linspace(5, 85, 17), np.linspace(0, 50, 5)  # pressures 0, 12.5, 25, 37.5, 50 kPa
    X, Y = np.meshgrid(x, y, indexing="ij")
    val = 1.0 + Y / 100 * np.cos(np.deg2rad(2 * X))  # extends below ~45 deg, contracts above
    has = np.ones(X.shape, bool)
    adm = np.ones(X.shape, bool)
    lc = None
    if "not_converged" in kinds:
        has[8:10, 4:] = False  # 45-50 deg at 50 kPa (below the limit: not past it)
    if "inadmissible" in kinds:
        adm[:2, 4:] = False
    if "beyond_limit" in kinds:
        lc = np.where(x > 50, 30.0, np.nan)  # past 50 deg: no equilibrium above 30 kPa
    raw = np.where(has & adm, val, 1e6)
    res = sweeps.finalize("alpha", "pressure", x, y, {name: raw}, has, admissible=adm, limit_curve=lc,
                          units={name: "-", "alpha": "deg", "pressure": "kPa"},
                          labels={name: "axial stretch λz (-)", "alpha": "fibre angle α (deg)",
                                  "pressure": "pressure P (kPa)"},
                          meta={"model": "tube", "standard": "extension", "primary": name,
                                "caption": ["elastomer: Dragon Skin 10, neo-Hookean μ = 85 kPa",
                                            "geometry: Ri = 6.35 mm, wall = 2 mm"],
                                "grid": "17 × 5 = 85 cells"})
    return res, val


def legend_texts(fig):
    return [t.get_text() for a in fig.axes if a.get_legend() for t in a.get_legend().get_texts()]


def colourbar(fig):
    return [c for c in fig.axes[0].collections if c.get_gid() == "data"][0].colorbar.ax


def notes(fig):
    return [a for a in fig.axes if not a.axison][0]


def mask_artists(ax):
    return {c.get_gid()[len(pmaps.MASK_GID):]: c for c in ax.collections
            if (c.get_gid() or "").startswith(pmaps.MASK_GID)}


def covered(coll, x, y):
    """(nx, ny) bool: cell centres inside one of the collection's rectangles."""
    inside = np.zeros((x.size, y.size), bool)
    X, Y = np.meshgrid(x, y, indexing="ij")
    for path in coll.get_paths():
        (x0, y0), (x1, y1) = path.vertices.min(0), path.vertices.max(0)
        inside |= (X > x0) & (X < x1) & (Y > y0) & (Y < y1)
    return inside


def test_masked_cells_are_outside_the_colour_scale():
    res, val = result()
    fig = plots.plot_map(res)
    ax = fig.axes[0]
    (mesh,) = [c for c in ax.collections if c.get_gid() == "data"]
    arr = mesh.get_array().reshape(res.y.size, res.x.size).T  # the QuadMesh holds (ny, nx)
    mask = np.ma.getmaskarray(arr)
    np.testing.assert_array_equal(mask, res.mask)  # masked cells are masked in the coloured mesh
    assert res.mask.sum() > 10 and not np.any(np.asarray(arr.filled(0.0)) > 100)
    # the colour bar spans the cells that hold an answer only
    ok = val[~res.mask]
    assert mesh.norm.vmin == pytest.approx(ok.min()) and mesh.norm.vmax == pytest.approx(ok.max())
    cb = mesh.colorbar
    assert cb.vmin == pytest.approx(ok.min()) and cb.vmax == pytest.approx(ok.max())
    assert cb.ax.get_ylabel() == "axial stretch λz (-)"
    # each cause is its own hatched artist covering exactly its cells, with its legend entry
    arts = mask_artists(ax)
    assert set(arts) == {"beyond_limit", "not_converged", "inadmissible"}
    for kind, coll in arts.items():
        assert coll.get_hatch() == style.MASKS[kind]["hatch"]
        np.testing.assert_array_equal(covered(coll, res.x, res.y), getattr(res, kind), err_msg=kind)
    texts = legend_texts(fig)
    for kind in arts:
        n = int(getattr(res, kind).sum())
        assert any(t.endswith(f": {n} cells") for t in texts), (kind, texts)
    assert any("limit pressure P" in t for t in texts)
    fig.clf()


def test_only_the_causes_present_get_a_legend_entry_and_no_contour_crosses_a_mask():
    res, _ = result(kinds=("beyond_limit",))
    fig = plots.plot_map(res, contours=[0.9, 0.95, 1.0, 1.05])
    ax = fig.axes[0]
    assert set(mask_artists(ax)) == {"beyond_limit"}
    texts = legend_texts(fig)
    assert sum("cells" in t for t in texts) == 1
    assert not any("not converge" in t or "inadmissible" in t for t in texts)
    # contour vertices stay within the answered cells (no line through the region past the limit)
    from matplotlib.contour import ContourSet

    (cs,) = [c for c in ax.collections if isinstance(c, ContourSet)]
    ok_hull = ~res.mask
    for segs in cs.allsegs:
        for seg in segs:
            for px, py in seg:
                i = np.searchsorted(pmaps._edges(res.x), px) - 1
                j = np.searchsorted(pmaps._edges(res.y), py) - 1
                assert ok_hull[np.clip(i, 0, res.x.size - 1), np.clip(j, 0, res.y.size - 1)], (px, py)
    fig.clf()


def test_titles_captions_units_and_pressure_ticks():
    res, _ = result()
    fig = plots.plot_map(res, highlight=(40.0, 25.0, "chosen design"))
    ax = fig.axes[0]
    assert ax.get_title().startswith("Extension map") and "axial stretch λz (-)" in ax.get_title()
    for text in (ax.get_xlabel(), ax.get_ylabel(), colourbar(fig).get_ylabel()):
        assert UNIT.search(text), text
    assert ax.get_ylabel() == "pressure P (kPa)" and ax.get_xlabel() == "fibre angle α (°)"
    ticks = [t.get_text() for t in ax.get_yticklabels()]
    assert "12.5" in ticks and "37.5" in ticks and "13" not in ticks  # the sampled pressures
    # every series is in the legend: the limit line and the highlighted design
    texts = legend_texts(fig)
    assert "chosen design" in texts
    lines = [ln for ln in ax.get_lines() if ln.get_linestyle() == "--"]
    assert len(lines) == 1 and any(t.startswith("limit pressure P") for t in texts)
    caption = [a for a in notes(fig).artists if hasattr(a, "txt")]
    text = caption[0].txt.get_text()
    assert "Dragon Skin 10" in text and "Ri = 6.35 mm" in text and "17 × 5 = 85 cells" in text
    fig.clf()


def test_contour_labels_are_few_and_away_from_masks():
    res, _ = result()
    fig = plots.plot_map(res, contours=12, max_labels=3)
    ax = fig.axes[0]
    labels = [t for t in ax.texts if t.get_text()]
    assert 1 <= len(labels) <= 3
    xe, ye = pmaps._edges(res.x), pmaps._edges(res.y)
    X, Y = np.meshgrid((res.x - xe[0]) / (xe[-1] - xe[0]), (res.y - ye[0]) / (ye[-1] - ye[0]), indexing="ij")
    for t in labels:
        px, py = t.get_position()
        u, v = (px - xe[0]) / (xe[-1] - xe[0]), (py - ye[0]) / (ye[-1] - ye[0])
        d = np.sqrt((X[res.mask] - u) ** 2 + (Y[res.mask] - v) ** 2).min()
        assert d >= 0.04, (t.get_text(), d)
    fig.clf()


def test_colour_map_is_diverging_about_the_centre_and_bar_is_linear():
    res, val = result(kinds=())
    fig = plots.plot_map(res)
    mesh = [c for c in fig.axes[0].collections if c.get_gid() == "data"][0]
    assert mesh.get_cmap().name == style.DIVERGING and mesh.norm.vcenter == 1.0
    assert colourbar(fig).get_yscale() == "linear"  # equal value steps, equal lengths
    assert not mask_artists(fig.axes[0]) and "cells" not in " ".join(legend_texts(fig))
    fig.clf()
    pos = sweeps.finalize("alpha", "pressure", res.x, res.y, {"kappa": np.abs(val - 1)},
                          np.ones(val.shape, bool), units={"kappa": "deg/mm"})
    fig = plots.plot_map(pos)
    mesh = [c for c in fig.axes[0].collections if c.get_gid() == "data"][0]
    assert mesh.get_cmap().name == style.SEQUENTIAL
    assert colourbar(fig).get_ylabel() == "kappa (°/mm)"
    fig.clf()


def test_line_plot_masks_are_labelled_spans():
    res, _ = result()
    one = sweeps.finalize("alpha", "pressure", res.x[-1:], res.y, {"lambda_z": res.outputs["lambda_z"][-1:]},
                          ~res.not_converged[-1:], limit_curve=res.limit_curve[-1:],
                          units={"lambda_z": "-", "pressure": "kPa", "alpha": "deg"})
    fig = plots.plot_map(one)
    ax = fig.axes[0]
    assert UNIT.search(ax.get_xlabel()) and UNIT.search(ax.get_ylabel())
    texts = legend_texts(fig)
    assert texts[0] == "lambda_z" and any("past the limit point" in t for t in texts)
    assert any((p.get_gid() or "").startswith(pmaps.MASK_GID) for p in ax.patches)
    fig.clf()


def test_progress_names_compiling_and_each_chunk():
    buf = io.StringIO()
    prog = sweeps.Progress("toy", after_s=0.0, stream=buf)
    from test_sweeps import A, P, point

    sweeps.grid_sweep(point, A * 1.01, P, progress=prog)  # new values: the automatic chunk
    text = buf.getvalue()
    n = A.size * P.size
    lines = [ln for ln in text.splitlines() if "solving chunk" in ln]
    assert len(lines) == sweeps.MIN_CHUNKS  # 77 states: 8 chunks of 10 (the automatic chunk)
    assert re.search(rf"solving chunk 1/8 \(cells 1-10 of {n}\), \d+\.\d s elapsed", lines[0])
    assert re.search(rf"solving chunk 8/8 \(cells 71-{n} of {n}\)", lines[-1])
    assert "left" in lines[1]
    assert text.splitlines()[-1].startswith(f"softjax toy: done, {n} cells")


def test_default_chunk_is_smaller_than_the_grid():
    mesh = sweeps.make_mesh()
    assert sweeps.auto_chunk(81, weight=81, mesh=mesh) * 81 < 81 * 81
    assert -(-81 // sweeps.auto_chunk(81, weight=81, mesh=mesh)) >= sweeps.MIN_CHUNKS
    assert sweeps.auto_chunk(10**6, mesh=mesh) <= sweeps.DEFAULT_CHUNK


def test_cli_map_progress_lines_and_quiet(tmp_path, capsys):
    from softjax.cli import main

    argv = ["map", "bending", "--x", "5", "45", "9", "--y", "0", "60", "4", "--no-cache"]
    assert main([*argv, "--out", str(tmp_path / "a")]) == 0
    err = capsys.readouterr().err
    assert "softjax map bending: compiling the chunk function" in err or "solving chunk 1/" in err
    assert re.search(r"solving chunk 1/\d+ \(cells 1-\d+ of 36\)", err)
    assert "drawing the figure" in err
    assert main([*argv, "--out", str(tmp_path / "b"), "--quiet"]) == 0
    assert capsys.readouterr().err == ""
