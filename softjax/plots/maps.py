"""Publication-quality figures of design-space maps (:class:`softjax.maps.sweeps.SweepResult`).

``fig = plot_map(result)`` draws one output as a heat map over x (horizontal) and y (vertical, the
pressure for the standard maps), in the shared style of :mod:`softjax.plots.style`:

* a title naming the map and the output, axes labelled ``name (unit)``, a colour bar labelled with the
  output's name and unit whose range comes from the cells that hold an answer only (state ``ok``);
  a sequential map (``cividis``) or, for an output with a natural centre (λz = 1, τ = 0, a twist = 0)
  that the data straddle, a diverging one (``PuOr_r``) with the centre at the neutral colour and a
  colour bar drawn linear in the value (so the two sides are not stretched to equal length);
* every masked cell outside the colour scale: the colour-mapped mesh is masked there and each cause
  (past the limit point, not converged, inadmissible: :data:`softjax.plots.style.MASKS`) is its own
  hatched grey artist with a legend entry (only the causes present, with their cell counts);
* thin contour lines of the masked field (no line runs across a masked region), a few inline labels
  placed away from masked cells and from each other;
* the limit curve, an optional highlighted design, and a caption box with the parameters (material,
  geometry, μ̄ and φ̄ for the bending tube, textiles and pressure definition for the textile
  actuator, the grid size).

It returns the figure (notebooks show it); ``save_map(result, fig, "out", "map")`` writes
``out/map.png`` and the data (``out/map.npz`` or ``out/map.csv``), each file atomically (complete or
absent).

matplotlib is imported lazily; scripts and tests should select the Agg backend
(``matplotlib.use("Agg")``), which :func:`use_agg` does.
"""

from __future__ import annotations

import csv
import io
import json
import os
import re
import textwrap

import numpy as np

from softjax.maps.sweeps import SweepResult
from softjax.plots import style

__all__ = ["plot_map", "save_map", "load_map", "use_agg", "TITLES", "MASK_GID"]

TITLES = {
    "extension": "Extension map: symmetric ±α fibre-reinforced tube",
    "twist": "Twist map: single-family (+α) fibre-reinforced tube",
    "bending": "Bending map: fibre-reinforced bending tube (±α)",
    "textile": "Textile map: textile bending actuator",
    "textile_twist": "Textile twist map: knits' wale at an angle θ (both knits)",
}
"""Title (first line) of each standard map; the second line names the output shown."""
MASK_GID = "mask:"
"""``gid`` prefix of the artists that draw masked cells (``"mask:beyond_limit"``, ...)."""
_DIVERGING = {"lambda_z": 1.0, "tau": 0.0, "twist_per_L": 0.0, "twist": 0.0}
_ORDER = ("beyond_limit", "not_converged", "inadmissible")
_LEGEND_TEXT = {"not_converged": "no converged stable state (the solve failed or the state is unstable)"}
_UNIT_TEXT = {"deg": "°", "deg/mm": "°/mm", "mm^3": "mm³", "": "-", "-": "-"}


def use_agg():
    """Select the non-interactive Agg backend (for scripts, tests and the CLI)."""
    import matplotlib  # on use: matplotlib costs ~0.5 s of start-up

    matplotlib.use("Agg", force=True)


def _edges(c):
    c = np.asarray(c, float)
    if c.size == 1:
        return np.array([c[0] - 0.5, c[0] + 0.5])
    mid = 0.5 * (c[1:] + c[:-1])
    return np.concatenate([[c[0] - (mid[0] - c[0])], mid, [c[-1] + (c[-1] - mid[-1])]])


def _unit(result, key):
    u = result.units.get(key)
    if u is None:  # an older result: the unit is the bracket of its label
        m = re.search(r"[\[(]([^\[\]()]*)[\])]\s*$", result.labels.get(key, ""))
        u = m.group(1) if m else "-"
    return _UNIT_TEXT.get(u, u)


def _name_of(result, key):
    text = result.labels.get(key, key)
    return re.sub(r"\s*[\[(][^\[\]()]*[\])]\s*$", "", text) or key


def _label(result, key):
    """``"name (unit)"`` of an output or axis (units shown as °, °/mm; ``(-)`` dimensionless)."""
    return style.label(_name_of(result, key), _unit(result, key))


def _masks(result, data):
    """Cause -> (nx, ny) bool of the cells without an answer, and the cells that hold one."""
    kinds = {"beyond_limit": np.asarray(result.beyond_limit, bool),
             "not_converged": np.asarray(result.not_converged, bool)}
    if result.inadmissible is not None:
        kinds["inadmissible"] = np.asarray(result.inadmissible, bool)
    masked = np.zeros(data.shape, bool)
    for m in kinds.values():
        masked |= m
    stray = ~masked & ~np.isfinite(data)  # no value although not flagged: never coloured either
    if stray.any():
        kinds["not_converged"] = kinds["not_converged"] | stray
        masked |= stray
    return {k: v for k, v in kinds.items() if v.any()}, ~masked


def _norm(name, data, valid):
    """Colour normalisation and colour map from the cells that hold an answer only."""
    import matplotlib.colors as mcolors  # on use: matplotlib costs ~0.5 s of start-up

    vals = data[valid]
    if vals.size == 0:
        return mcolors.Normalize(0.0, 1.0), style.SEQUENTIAL, None
    lo, hi = float(vals.min()), float(vals.max())
    c = _DIVERGING.get(name)
    tol = 1e-6 * max(abs(lo - c), abs(hi - c)) if c is not None else 0.0
    if c is not None and lo < c - tol and c + tol < hi:
        return mcolors.TwoSlopeNorm(vcenter=c, vmin=lo, vmax=hi), style.DIVERGING, c
    if not hi > lo:
        hi = lo + max(abs(lo), 1.0) * 1e-9
    return mcolors.Normalize(lo, hi), style.SEQUENTIAL, None


def _runs(col):
    """(start, stop) index runs of True in a 1-D bool array."""
    d = np.diff(np.concatenate([[0], col.astype(int), [0]]))
    return list(zip(np.nonzero(d == 1)[0], np.nonzero(d == -1)[0]))


def _mask_artist(ax, xe, ye, m, kind, zorder=1.5):
    """One PatchCollection of rectangles (runs along y, per x column) covering the cells of ``m``."""
    from matplotlib.collections import PatchCollection  # on use: matplotlib costs ~0.5 s of start-up
    from matplotlib.patches import Rectangle  # on use: matplotlib costs ~0.5 s of start-up

    rects = [Rectangle((xe[i], ye[a]), xe[i + 1] - xe[i], ye[b] - ye[a])
             for i in range(m.shape[0]) for a, b in _runs(m[i])]
    props = style.MASKS[kind]
    coll = PatchCollection(rects, facecolor=props["facecolor"], edgecolor=props["edgecolor"],
                           hatch=props["hatch"], linewidth=0.0, zorder=zorder)
    coll.set_gid(MASK_GID + kind)
    ax.add_collection(coll)
    return coll


def _mask_handle(kind, n):
    from matplotlib.patches import Patch  # on use: matplotlib costs ~0.5 s of start-up

    props = dict(style.MASKS[kind])
    text = _LEGEND_TEXT.get(kind, props.pop("label"))
    props.pop("label", None)
    return Patch(**props, label=f"{text}: {n} cells")


def _halo(width=2.2):
    from matplotlib import patheffects  # on use: matplotlib costs ~0.5 s of start-up

    return [patheffects.withStroke(linewidth=width, foreground="white", alpha=0.85)]


def plot_map(result: SweepResult, output: str | None = None, *, ax=None, highlight=None, title=None,
             contours: int | list | None = 8, cmap=None, figsize=None, dpi=150, caption=True,
             max_labels: int = 6):
    """Heat map of ``result.outputs[output]`` (default: the map's primary output) -> Figure.

    highlight: ``(x, y)`` of a design to mark (user units of the axes), or ``(x, y, "label")``;
    contours: number of contour levels, an explicit list of levels, or None; max_labels: most inline
    contour labels; caption: True (the map's parameters), False, or a list of extra lines; ax: draw
    into an existing Axes (its figure is returned; legend and caption then go inside, in the corners
    with the fewest answered cells). 1-D results (one axis of length 1) become line plots.
    """
    import matplotlib.pyplot as plt  # on use: matplotlib costs ~0.5 s of start-up

    name = output or result.meta.get("primary") or next(iter(result.outputs))
    if name not in result.outputs:
        raise ValueError(f"output {name!r} is not in this result; available: {', '.join(result.outputs)}")
    data = np.asarray(result.outputs[name], float)
    with style.context():
        notes = gs = None
        if ax is None:
            w, h = figsize or style.SIZES["map"]
            fig = plt.figure(figsize=(w, h), dpi=dpi, layout="constrained")
            if 1 in data.shape:
                ax = fig.add_subplot()
            else:
                top, bottom = fig.subfigures(2, 1, height_ratios=[h, 1.0])
                gs = top._subplotspec.get_gridspec()
                ax, notes = top.add_subplot(), bottom.add_subplot()
                notes.set_axis_off()
        else:
            fig = ax.figure
        if 1 in data.shape:
            return _plot_line(result, name, data, ax, fig, title, caption)
        _draw_map(result, name, data, ax, fig, notes, highlight, title, contours, cmap, caption, max_labels)
        if gs is not None:
            _fit_notes(fig, gs, notes, w, h)
    return fig


def _draw_map(result, name, data, ax, fig, notes, highlight, title, contours, cmap, caption, max_labels):
    from matplotlib.lines import Line2D  # on use: matplotlib costs ~0.5 s of start-up

    x, y = result.x, result.y
    xe, ye = _edges(x), _edges(y)
    kinds, valid = _masks(result, data)
    norm, default_cmap, center = _norm(name, data, valid)
    mesh = ax.pcolormesh(xe, ye, np.ma.masked_array(data, ~valid).T, cmap=cmap or default_cmap, norm=norm,
                         shading="flat", rasterized=True, zorder=1)
    mesh.set_gid("data")
    handles = []
    for kind in _ORDER:
        if kind in kinds:
            _mask_artist(ax, xe, ye, kinds[kind], kind)
            handles.append(_mask_handle(kind, int(kinds[kind].sum())))
    cb = fig.colorbar(mesh, ax=ax, fraction=0.05, pad=0.02)
    cb.set_label(_label(result, name))
    if center is not None:
        cb.ax.set_yscale("linear")  # honest: equal value steps are equal lengths on both sides
        ticks = [t for t in cb.get_ticks() if norm.vmin <= t <= norm.vmax]
        cb.set_ticks(sorted(set(ticks) | {center}))
    if contours is not None and valid.sum() > 3 and min(data.shape) > 2:
        _contours(ax, mesh, x, y, xe, ye, data, valid, contours, center, max_labels, ~valid)
    lc = result.limit_curve
    if lc is not None and np.any(np.isfinite(lc) & (lc >= ye[0]) & (lc <= ye[-1])):
        ax.plot(x, lc, color="k", lw=1.8, ls="--", zorder=3, path_effects=_halo(3.2))
        handles.append(Line2D([], [], color="k", lw=1.8, ls="--",
                              label=f"limit {_name_of(result, result.y_name)} (no equilibrium above)"))
    if result.critical is not None and np.isfinite(result.critical).any() and min(data.shape) > 1:
        p = result.meta.get("pressure_kpa")
        crit = np.where(np.isfinite(result.critical), result.critical, np.inf)
        if p is not None and (crit < p).any() and (crit > p).any():
            ax.contour(x, y, crit.T, levels=[p], colors="k", linewidths=1.8, linestyles="--", zorder=3)
            handles.append(Line2D([], [], color="k", lw=1.8, ls="--",
                                  label=f"limit at {style.fmt(p, 'kPa')} (no equilibrium beyond)"))
    if highlight is not None:
        hx, hy = highlight[0], highlight[1]
        lab = highlight[2] if len(highlight) > 2 else (
            f"design: {style.fmt(hx, result.units.get(result.x_name, ''))}, "
            f"{style.fmt(hy, result.units.get(result.y_name, ''))}")
        star = dict(marker="*", mfc=style.PALETTE["orange"], mec="k", mew=1.0, ls="none")
        ax.plot([hx], [hy], ms=15, zorder=4, **star)
        handles.append(Line2D([], [], ms=11, label=lab, **star))
    ax.set_xlim(xe[0], xe[-1])
    ax.set_ylim(ye[0], ye[-1])
    ax.grid(False)
    ax.set_xlabel(_label(result, result.x_name))
    ax.set_ylabel(_label(result, result.y_name))
    _sample_ticks(ax.xaxis, x)
    _sample_ticks(ax.yaxis, y)
    ax.set_title(title or _title(result, name))
    lines = _caption_lines(result) if caption is True else list(caption or [])
    _notes(ax, notes, handles, lines, valid)


def _sample_ticks(axis, values):
    """Ticks at the sampled values when there are few (so 12.5 reads 12.5), labelled with %g."""
    import matplotlib.ticker as mticker  # on use: matplotlib costs ~0.5 s of start-up

    values = np.asarray(values, float)
    if 2 <= values.size <= 9:
        axis.set_major_locator(mticker.FixedLocator(values))
    axis.set_major_formatter(mticker.FuncFormatter(lambda v, _: f"{v:.6g}" if abs(v) > 1e-12 else "0"))


def _contours(ax, mesh, x, y, xe, ye, data, valid, contours, center, max_labels, masked):
    field = np.ma.masked_array(data, ~valid)
    # rows that are constant across x (the undeformed P = 0 state) would trace a level along the grid
    # line: leave them out of the contouring
    const = np.all(np.abs(data - data[:1, :]) <= 1e-12 * np.maximum(np.abs(data[:1, :]), 1.0), axis=0)
    const &= np.all(valid, axis=0)
    if (~const).sum() < 2:
        return
    field = np.ma.masked_where(np.broadcast_to(const[None, :], data.shape), field)
    levels = _nice_levels(data[valid], contours, center) if isinstance(contours, int) else list(contours)
    if not len(levels):
        return
    # black on light colours, white on dark ones (readable at both ends of the colour map)
    colors = [_ink(mesh.get_cmap()(mesh.norm(v))) for v in levels]
    cs = ax.contour(x, y, field.T, levels=levels, colors=colors, linewidths=0.7, zorder=2,
                    negative_linestyles="solid")
    if max_labels:
        _label_contours(ax, cs, xe, ye, x, y, masked, max_labels, center)


def _label_contours(ax, cs, xe, ye, x, y, masked, max_labels, center=None):
    """At most ``max_labels`` inline labels, each at the point of its level farthest from masked cells,
    the frame and the labels already placed (none closer than 4 % of the axes to a masked cell)."""
    sx, sy = xe[-1] - xe[0], ye[-1] - ye[0]
    X, Y = np.meshgrid((x - xe[0]) / sx, (y - ye[0]) / sy, indexing="ij")
    avoid = np.column_stack([X[masked], Y[masked]]) if masked.any() else np.empty((0, 2))
    present = [i for i, segs in enumerate(cs.allsegs) if any(len(s) > 1 for s in segs)]
    if not present:
        return
    step = max(1, -(-len(present) // max_labels))
    chosen = present[len(present) % step // 2::step][:max_labels] if step > 1 else present
    mid = [i for i in present if center is not None and np.isclose(cs.levels[i], center)]
    if mid and mid[0] not in chosen:  # the centre level (lambda_z = 1, tau = 0) is always labelled
        chosen = sorted(set(chosen[: max_labels - 1]) | set(mid))
    positions, levels = [], []
    for i in chosen:
        pts = np.concatenate([s for s in cs.allsegs[i] if len(s) > 1])
        pn = np.column_stack([(pts[:, 0] - xe[0]) / sx, (pts[:, 1] - ye[0]) / sy])
        d = np.minimum.reduce([pn[:, 0], 1 - pn[:, 0], pn[:, 1], 1 - pn[:, 1]]) * 1.5
        if len(avoid):
            dm = np.sqrt(((pn[:, None, :] - avoid[None, :, :]) ** 2).sum(-1)).min(1)
            d = np.minimum(d, dm)
        if positions:
            pp = np.array([[(px - xe[0]) / sx, (py - ye[0]) / sy] for px, py in positions])
            d = np.minimum(d, 0.6 * np.sqrt(((pn[:, None, :] - pp[None, :, :]) ** 2).sum(-1)).min(1))
        k = int(np.argmax(d))
        if d[k] < 0.04:
            continue
        positions.append((float(pts[k, 0]), float(pts[k, 1])))
        levels.append(cs.levels[i])
    if positions:
        texts = ax.clabel(cs, levels=levels, manual=positions, inline=True, fontsize=7,
                          fmt=lambda v: f"{v:g}")
        for t in texts:
            t.set_fontweight("bold")


def _ink(rgba):
    """"k" or "w", whichever contrasts with the colour ``rgba`` (relative luminance)."""
    r, g, b = np.asarray(rgba[:3], float) ** 2.2  # approximately linear light
    lum = 0.2126 * r + 0.7152 * g + 0.0722 * b
    return "k" if lum > 0.18 else "w"


def _nice_levels(finite, n, center):
    import matplotlib.ticker as mticker  # on use: matplotlib costs ~0.5 s of start-up

    lo, hi = float(finite.min()), float(finite.max())
    if not hi > lo:
        return []
    tol = 1e-6 * (hi - lo)  # levels inside the data range only (round-off near 0 draws no contour)
    levels = [v for v in mticker.MaxNLocator(n).tick_values(lo, hi) if lo + tol < v < hi - tol]
    if center is not None and lo + tol < center < hi - tol and center not in levels:
        levels = sorted(levels + [center])
    return levels


def _title(result, name):
    std = result.meta.get("standard")
    head = TITLES.get(std) or (f"{result.meta.get('model', 'model')} map: "
                               f"{_name_of(result, result.x_name)} × {_name_of(result, result.y_name)}")
    return f"{head}\n{_label(result, name)}"


def _caption_lines(result):
    meta = result.meta
    lines = [ln for ln in meta.get("caption", [])]
    p = meta.get("pressure_kpa")
    if p is not None and result.y_name != "pressure":
        lines.append(f"pressure P = {style.fmt(p, 'kPa')}")
    nx, ny = result.x.size, result.y.size
    lines.append("grid: " + meta.get("grid", f"{nx} × {ny} = {nx * ny} cells"))
    if result.mask.any():
        lines.append("coloured: only cells whose state is ok (others: legend)")
    return lines


def _notes(ax, notes, handles, lines, valid):
    """Legend and caption: in the notes row below the map, or inside ``ax`` in emptier corners."""
    lines = [w for ln in lines for w in textwrap.wrap(ln, 58, subsequent_indent="  ")]
    if notes is not None:
        notes._softjax_notes = (handles, lines)
        return
    # inside a caller's axes: one box below the axes (the legend, the caption as its title), a fixed
    # distance under the tick labels and the axis label
    from matplotlib.transforms import ScaledTranslation

    if not handles and not lines:
        return
    below = ax.transAxes + ScaledTranslation(0.0, -0.5, ax.figure.dpi_scale_trans)
    leg = ax.legend(handles=handles or [], loc="upper left", bbox_to_anchor=(0.0, 0.0), bbox_transform=below,
                    title="\n".join(lines) if lines else None, title_fontsize=7, fontsize=7, frameon=True,
                    framealpha=0.95, alignment="left", borderaxespad=0.0)
    leg.get_frame().set_edgecolor("0.6")

def _fit_notes(fig, gs, notes, w, h):
    """Legend and caption in the row below the map: side by side when they fit the width, else
    stacked; the row is as tall as its content (the figure grows by that height)."""
    handles, lines = notes._softjax_notes
    r = fig.canvas.get_renderer()
    leg = notes.legend(handles=handles, loc="upper left", frameon=False, borderaxespad=0.2,
                       handlelength=2.2, handleheight=1.2) if handles else None
    box = style.caption(notes, lines, loc="upper right") if lines else None
    size = [(a.get_window_extent(r).width / fig.dpi, a.get_window_extent(r).height / fig.dpi)
            if a is not None else (0.0, 0.0) for a in (leg, box)]
    if leg is not None and box is not None and size[0][0] + size[1][0] + 0.4 > w:
        box.remove()
        box = style.caption(notes, lines, loc="lower left")
        hn = size[0][1] + size[1][1] + 0.3
    else:
        hn = max(size[0][1], size[1][1]) + 0.2
    hn = max(hn, 0.3)
    gs.set_height_ratios([h, hn])
    fig.set_size_inches(w, h + hn)


def _plot_line(result, name, data, ax, fig, title, caption):
    from matplotlib.lines import Line2D  # on use: matplotlib costs ~0.5 s of start-up

    along_y = data.shape[0] == 1
    t = result.y if along_y else result.x
    v = data[0] if along_y else data[:, 0]
    kinds, _ = _masks(result, data)
    te = _edges(t)
    line = ax.plot(t, v, color=style.CYCLE[0], lw=2, marker="o", ms=3)[0]
    handles = [Line2D([], [], color=line.get_color(), lw=2, marker="o", ms=3, label=_name_of(result, name))]
    for kind in _ORDER:
        if kind in kinds:
            m = kinds[kind][0] if along_y else kinds[kind][:, 0]
            props = {k: val for k, val in style.MASKS[kind].items() if k != "label"}
            for a, b in _runs(m):
                ax.axvspan(te[a], te[b], lw=0, zorder=0, gid=MASK_GID + kind, **props)
            handles.append(_mask_handle(kind, int(m.sum())))
    ax.set_xlabel(_label(result, result.y_name if along_y else result.x_name))
    ax.set_ylabel(_label(result, name))
    ax.set_title(title or _title(result, name))
    ax.legend(handles=handles, loc="best")
    lines = _caption_lines(result) if caption is True else list(caption or [])
    if lines:
        style.caption(ax, [w for ln in lines for w in textwrap.wrap(ln, 58)], loc="lower right")
    return fig


# --------------------------------------------------------------------------------------------
# saving
# --------------------------------------------------------------------------------------------


def _base(path):
    root, ext = os.path.splitext(os.fspath(path))
    return root if ext.lower() in (".png", ".npz", ".csv") else os.fspath(path)


def _csv_columns(result: SweepResult) -> dict:
    X, Y = np.meshgrid(result.x, result.y, indexing="ij")
    cols = {result.x_name: X, result.y_name: Y, **result.outputs,
            "not_converged": result.not_converged.astype(int),
            "beyond_limit": result.beyond_limit.astype(int)}
    if result.inadmissible is not None:
        cols["inadmissible"] = result.inadmissible.astype(int)
    if result.limit_curve is not None:
        cols["limit_" + result.y_name] = np.broadcast_to(result.limit_curve[:, None], X.shape)
    if result.critical is not None:
        cols["critical_pressure"] = result.critical
    return cols


def _write_csv(cols: dict, fh) -> None:
    text = io.TextIOWrapper(fh, encoding="utf-8", newline="")
    try:
        w = csv.writer(text)
        w.writerow(list(cols))
        for row in zip(*(np.ravel(v) for v in cols.values())):
            w.writerow([f"{float(v):.12g}" for v in row])
        text.flush()
    finally:
        text.detach()


def save_map(result: SweepResult, fig, folder, name: str = "map", data: str = "npz", dpi: int = 200,
             on_written=None) -> dict:
    """Write ``folder/<name>.png`` (the figure) and the data, each file atomically.

    Parameters
    ----------
    result : SweepResult
        The map (user units).
    fig : matplotlib.figure.Figure or None
        From :func:`plot_map`; None writes the data only.
    folder : str or Path
        Output folder (created if needed). Nothing is written outside it.
    name : str
        File name stem (no folder, no suffix), e.g. ``"map_twist"``.
    data : str
        ``"npz"`` (every array + a JSON ``meta`` string), ``"csv"`` (one row per cell: x, y, every
        output, the masks and the limit pressure of the cell's x) or ``"none"``.
    dpi : int
        Resolution of the PNG, dots per inch.
    on_written : callable, optional
        ``on_written(path)`` after each file is complete.

    Returns
    -------
    dict
        ``{"png": path, "npz" or "csv": path}`` of the files written (str). Each file is written
        through a temporary sibling and renamed (:func:`softjax.io.outputs.atomic_write`): it is
        either complete or absent (a previous file of that name stays until replaced).
    """
    # on use: not loaded by `import softjax`
    from softjax.io.outputs import atomic_write, save_figure, save_npz

    if data not in ("npz", "csv", "none"):
        raise ValueError(f"data = {data!r} must be 'npz', 'csv' or 'none'")
    name = os.fspath(name)
    if not name or os.path.basename(name) != name or name in (".", ".."):
        raise ValueError(f"name = {name!r} must be a plain file name stem (no folder)")
    base = os.path.join(os.fspath(folder), _base(name))
    done = on_written or (lambda path: None)
    written = {}
    if fig is not None:
        written["png"] = os.fspath(save_figure(fig, base + ".png", dpi=dpi))
        done(written["png"])
    if data == "npz":
        arrays = result.to_npz_dict()
        meta = dict(result.meta, x_name=result.x_name, y_name=result.y_name, units=result.units,
                    labels=result.labels)
        written["npz"] = os.fspath(save_npz(base + ".npz", meta=json.dumps(meta, default=str), **arrays))
        done(written["npz"])
    elif data == "csv":
        cols = _csv_columns(result)
        written["csv"] = os.fspath(atomic_write(base + ".csv", lambda fh: _write_csv(cols, fh), "wb"))
        done(written["csv"])
    return written


def load_map(path) -> SweepResult:
    """Read a map written by :func:`save_map` as NPZ back into a :class:`SweepResult`."""
    base = _base(path)
    with np.load(base + ".npz") as z:
        meta = json.loads(str(z["meta"]))
        xn, yn = meta.pop("x_name"), meta.pop("y_name")
        units, labels = meta.pop("units"), meta.pop("labels")
        skip = {xn, yn, "not_converged", "beyond_limit", "inadmissible", "limit_curve", "critical", "meta"}
        outs = {k: z[k] for k in z.files if k not in skip}
        return SweepResult(xn, yn, z[xn], z[yn], outs, z["not_converged"], z["beyond_limit"],
                           z["limit_curve"] if "limit_curve" in z.files else None,
                           z["critical"] if "critical" in z.files else None,
                           z["inadmissible"] if "inadmissible" in z.files else None, units, labels, meta)
