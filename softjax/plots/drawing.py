"""The fabrication drawing of a recipe: the mandrel with its segments, to scale (mm).

:func:`figure` draws a side view of the actuator as it is built, from recipe.json's dictionary
(:func:`softjax.reports.recipe.build`): the fabrication-rounded segment lengths laid end to end
along the mandrel from the base allowance, the segment boundaries with their start positions dimensioned
in mm, the segment lengths, and over each segment its fibres at the actual angle (docs/physics.md
section 2.1: a fibre at alpha from the hoop direction is a helix of pitch ``2 pi R tan|alpha|`` on the
fibre layer's radius R; the drawing shows the front half of every wound fibre, the rounded count per
family, the +alpha and -alpha families in two colours). Bending segments show their strain-limited
half (the wall below the axis, phi in (-90, 90) deg, section 3.1) and the neutral axis at
``Ri cos(phi_bar)`` below the axis. Labels give the rounded values with the exact ones in brackets.

Style as the glove's cutting pattern (softjax.plots.glove): equal aspect, mm axes, a light grid.
Call :func:`softjax.plots.use_agg` (or ``matplotlib.use("Agg")``) in scripts and tests first.
:func:`save` writes ``fabrication.png`` and ``fabrication.svg`` atomically.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from softjax.plots import style

C_PLUS, C_MINUS = "#1f4e9c", "#b8322a"
C_BEND, C_TUBE, C_LIMIT = "#e07b00", "#5b8fd1", "#f3c98b"
NAMES = ("fabrication.png", "fabrication.svg")
"""The files :func:`save` writes."""
DPI = 130


def helix_front(x0: float, x1: float, radius: float, alpha_deg: float, phase: float, n_pts: int = 400):
    """Side view (x along the axis, y up) of the front half of one helical fibre over [x0, x1].

    Parameters
    ----------
    x0, x1 : float
        Axial extent, mm.
    radius : float
        Winding radius, mm.
    alpha_deg : float
        Fibre angle from the hoop direction, deg (its sign picks the hand).
    phase : float
        Angular position of the fibre at x0, rad.
    n_pts : int
        Points per pitch (at least 2000 over the extent in all).

    Returns
    -------
    (x, y) : ndarray
        The curve, mm; NaN where the fibre runs on the back half (``cos theta < 0``), which breaks the line.
    """
    a = np.radians(alpha_deg)
    t = np.tan(abs(a))
    if t < 1e-9:  # a hoop fibre: a vertical line at x0
        return np.array([x0, x0]), np.array([-radius, radius])
    pitch = 2.0 * np.pi * radius * t
    m = max(2000, int(n_pts * (x1 - x0) / pitch))
    x = np.linspace(x0, x1, m)
    theta = phase + np.sign(a) * (x - x0) / (radius * t)
    y = radius * np.sin(theta)
    y = np.where(np.cos(theta) >= 0.0, y, np.nan)
    return x, y


def figure(rec: dict):
    """The fabrication drawing of a recipe, not saved.

    Parameters
    ----------
    rec : dict
        recipe.json's dictionary (:func:`softjax.reports.recipe.build`): its ``geometry``,
        ``mandrel``, ``segments`` (``rounded`` values drawn) and ``rounded_recipe``.

    Returns
    -------
    matplotlib.figure.Figure
        Side view to scale, mm, laid out already (:func:`softjax.plots.style.tight_once`). The caller
        saves and closes it (:func:`save` does both).
    """
    import matplotlib.pyplot as plt  # on use: matplotlib costs ~0.5 s of start-up
    from matplotlib.patches import Rectangle  # on use: matplotlib costs ~0.5 s of start-up

    g, man, segs = rec["geometry"], rec["mandrel"], rec["segments"]
    Ri, Ro = g["inner_radius_mm"], g["outer_radius_mm"]
    phib = np.radians(g["phi_bar_deg"])
    total = man["length_rounded_mm"]
    fig, ax = plt.subplots(figsize=(15.0, 6.0))
    base, tip = man["base_allowance_mm"], man["tip_allowance_mm"]
    for x0, w in ((0.0, base), (total - tip, tip)):
        if w > 0:
            ax.add_patch(Rectangle((x0, -Ro), w, 2 * Ro, fc="#dddddd", ec="k", lw=0.6, hatch="xx", zorder=1))
            ax.text(x0 + w / 2, Ro + 1.5, f"allowance\n{w:g}", ha="center", va="bottom", fontsize=7)
    # the mandrel (radius Ri): the recipe's mandrel length, allowances included, no more
    ax.add_patch(Rectangle((0.0, -Ri), total, 2 * Ri, fc="#f2f2f2", ec="#999999", lw=0.6, ls="--",
                           zorder=0, label=f"mandrel, radius Ri = {Ri:g}, length {total:g}"))
    done = set()
    for k, s in enumerate(segs):
        r = s["rounded"]
        x0, x1 = r["start_mm"], r["end_mm"]
        bend = s["type"] == "bending"
        ax.add_patch(Rectangle((x0, -Ro), x1 - x0, 2 * Ro, fc=C_BEND if bend else C_TUBE, alpha=0.13,
                               ec="none", zorder=1))
        if bend:
            sl = s.get("strain_limiting_layer") or {}
            what = ", ".join(x for x in (sl.get("elastomer"), f"{sl['modulus_kpa']:g} kPa"
                                         if sl.get("modulus_kpa") is not None else None) if x)
            lab = None if "limit" in done else (
                f"strain-limited half ({sl.get('side', 'bottom')} side" + (f", {what}" if what else "")
                + "; bends towards it)")
            done.add("limit")
            ax.add_patch(Rectangle((x0, -Ro), x1 - x0, Ro, fc=C_LIMIT, ec="none", alpha=0.55, hatch="////",
                                   zorder=1, label=lab))
            yn = -Ri * np.cos(phib)
            lab = None if "na" in done else (
                f"neutral axis, Ri cos(phi_bar) = {Ri * np.cos(phib):.2f} below the axis")
            done.add("na")
            ax.plot([x0, x1], [yn, yn], color="k", ls="-.", lw=0.8, zorder=3, label=lab)
        for edge in (Ro, -Ro):
            ax.plot([x0, x1], [edge, edge], color="k", lw=1.0, zorder=4)
        n = int(r["fibres_per_family"])
        for sign, col in ((1, C_PLUS), (-1, C_MINUS)):
            if s["fibre_families"] == 1 and sign < 0:
                continue
            a = sign * abs(r["fibre_angles_deg"][0])
            for j in range(n):
                ph = 2 * np.pi * j / max(n, 1) + (0.0 if sign > 0 else np.pi / max(n, 1))
                x, y = helix_front(x0, x1, Ro, a, ph)
                key = f"fam{sign}"
                lab = None if key in done else (f"fibres at +alpha ({g['fibre']})" if sign > 0
                                                else "fibres at -alpha")
                done.add(key)
                ax.plot(x, y, color=col, lw=0.7, zorder=5, label=lab)
        # label above the segment (staggered so short neighbours do not overlap)
        a_txt = f"±{abs(r['fibre_angles_deg'][0]):g}°" if s["fibre_families"] == 2 else \
            f"{r['fibre_angles_deg'][0]:g}° (one family)"
        lines = [
            f"{s['name']} ({s['type']})",
            f"L {r['initial_length_mm']:g} ({s['initial_length_mm']:.2f})",
            f"α {a_txt} ({abs(s['fibre_angles_deg'][0]):.2f})",
            f"{n} fibre{'s' if n != 1 else ''}/family",
        ]
        if s["elastomer"] != g["elastomer"] or bend:
            lines.append(f"{s['elastomer']}" + (f", μ̄ {s['modulus_kpa']:g} kPa" if bend else ""))
        ytxt = Ro + 2.0 + (11.0 if k % 2 else 0.0)
        xm = 0.5 * (x0 + x1)
        ax.text(xm, ytxt, "\n".join(lines), ha="center", va="bottom", fontsize=7,
                color=C_BEND if bend else "#1b3f7a", zorder=6)
        if k % 2:
            ax.plot([xm, xm], [Ro + 0.3, ytxt - 0.3], color="#999999", lw=0.5, zorder=2)
        # length dimension below
        yd = -Ro - 6.0
        ax.annotate("", (x0, yd), (x1, yd), arrowprops=dict(arrowstyle="<->", lw=0.7, shrinkA=0, shrinkB=0))
        ax.text(xm, yd + 0.6, f"{r['initial_length_mm']:g}", ha="center", va="bottom", fontsize=7)
    # boundaries and start positions
    bounds = [s["rounded"]["start_mm"] for s in segs] + [segs[-1]["rounded"]["end_mm"]]
    for b in bounds:
        ax.plot([b, b], [-Ro - 9.5, Ro], color="k", lw=0.9, zorder=4)
        ax.text(b, -Ro - 10.0, f"{b:g}", rotation=90, ha="center", va="top", fontsize=7)
    ax.text(bounds[0] - 3.0, -Ro - 10.0, "start on\nmandrel", ha="right", va="top", fontsize=7)
    yt = -Ro - 21.0
    ax.annotate("", (0.0, yt), (total, yt), arrowprops=dict(arrowstyle="<->", lw=0.8, shrinkA=0, shrinkB=0))
    ax.text(total / 2, yt + 0.6, f"mandrel length {total:g} (exact {man['length_mm']:.2f})", ha="center",
            va="bottom", fontsize=8)
    rr = rec.get("rounded_recipe", {})
    notes = [
        f"Ri {Ri:g}, wall {g['wall_mm']:g} (outer radius {Ro:g}); fibres ({g['fibre']}, radius "
        f"{g['fibre_radius_mm']:g}) wound on radius {Ro:g}; elastomer {g['elastomer']}",
        f"rounded: lengths to {rr.get('rounding', {}).get('length_step_mm', 0.5):g} mm, angles to "
        f"{rr.get('rounding', {}).get('angle_step_deg', 1):g}°, fibres per family = round("
        f"{g['fibre_density']:g} sin|α|); exact values in brackets",
    ]
    if rr.get("evaluated"):
        mx = rr["max_abs_error"]["rounded"]
        ok = "every state ok" if rr["all_states_ok"] else f"NOT OK at {len(rr['not_ok'])} configuration(s)"
        errs = ", ".join(f"{k.split('_')[0]} {v:.3f} {'mm' if k.endswith('mm') else '°'}"
                         for k, v in mx.items() if v is not None)
        notes.append(f"rounded recipe at the design's pressures: max |error| {errs}; {ok}")
    # the notes go below the legend (a row of three columns), so the two never share a line
    ax.text(0.0, -0.30, "\n".join(notes), transform=ax.transAxes, fontsize=7.5, va="top", ha="left",
            bbox=dict(fc="white", ec="#cccccc", alpha=0.9))
    ax.set_aspect("equal")
    ax.set_xlim(-12.0, total + 12.0)
    ax.set_ylim(-Ro - 26.0, Ro + 30.0)
    ax.set_xlabel("position along the mandrel from the base (mm)")
    ax.set_ylabel("mm")
    ax.grid(True, lw=0.3, alpha=0.5)
    ax.set_title(f"{rec['name']}: fabrication drawing, side view to scale (mm, degrees; fibre angles "
                 "from the hoop direction)", fontsize=10)
    ax.legend(loc="upper left", bbox_to_anchor=(0.0, -0.15), fontsize=7, ncol=3, frameon=False)
    return style.tight_once(fig)


def save(rec: dict, out) -> list[Path]:
    """Write :data:`NAMES` (PNG and SVG of :func:`figure`) into the folder ``out``, each atomically.

    Parameters
    ----------
    rec : dict
        recipe.json's dictionary.
    out : str or Path
        Output folder.

    Returns
    -------
    list of Path
        fabrication.png and fabrication.svg, both cropped to the drawing (as ``bbox_inches="tight"``,
        with one bounding box measured once for both files).
    """
    import matplotlib as mpl  # on use: matplotlib costs ~0.5 s of start-up
    import matplotlib.pyplot as plt  # on use: matplotlib costs ~0.5 s of start-up

    from softjax.io.outputs import save_figure  # on use: not loaded by `import softjax`

    fig = figure(rec)
    try:
        box = fig.get_tightbbox(fig.canvas.get_renderer()).padded(mpl.rcParams["savefig.pad_inches"])
        return [save_figure(fig, Path(out) / name, dpi=DPI, bbox_inches=box) for name in NAMES]
    finally:
        plt.close(fig)
