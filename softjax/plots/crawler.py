"""The PNG of a designed pipe crawler (:mod:`softjax.crawler.segments`; its recipe.json:
:mod:`softjax.reports.crawler`).

:func:`figure` draws the crawler and :func:`plot` saves that figure atomically.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from softjax.io.outputs import save_figure

#: dots per inch of the saved PNG
DPI = 110


def figure(crawler, results):
    """The crawler figure, not saved.

    (top) every segment's half-section in the pipe, mm axes, at rest (dashed) and at its own operating
    pressure (filled; an anchor is drawn held by the wall at its touch length), with its requirement;
    (bottom) operating, touch and limit pressures per segment, kPa.

    Parameters
    ----------
    crawler : softjax.crawler.file.Crawler
        The parsed crawler file.
    results : sequence of softjax.crawler.segments.SegmentResult
        :func:`softjax.crawler.segments.design` (one per segment, user units).

    Returns
    -------
    matplotlib.figure.Figure
        The caller saves and closes it (:func:`plot` does both).
    """
    # pyplot on use: importing this module stays cheap (start-up time), and the backend is the
    # caller's (the CLI selects Agg)
    import matplotlib.pyplot as plt

    R = 0.5 * crawler.pipe_diameter_mm
    col = {"anchor": "tab:blue", "extender": "tab:green", "rotator": "tab:orange"}
    fig, (ax, bx) = plt.subplots(2, 1, figsize=(12, 7.5), gridspec_kw={"height_ratios": [1.5, 1]})
    z = 0.0
    gap = 6.0
    for r in results:
        ro0, l0 = r.outer_radius_rest_mm, r.length_mm
        ri0 = crawler.Ri_mm
        if r.role == "anchor" and r.touches_wall:
            lam, ro, ri = r.lambda_z_at_touch, R, r.ri_at_touch_mm  # held by the wall from then on
        else:
            lam, ro, ri = r.lambda_z, r.ro_mm, r.ri_mm
        ll = lam * l0
        c = col[r.role]
        for s in (1, -1):
            ax.fill_between([z, z + ll], s * ro, s * ri, color=c, alpha=0.45, lw=0)
            ax.plot([z, z + l0, z + l0, z, z], s * np.array([ro0, ro0, ri0, ri0, ro0]), "k--", lw=0.8)
        txt = (
            f"{r.name}\n{r.role}, {r.pressure_kpa:g} kPa\nalpha "
            + "/".join(f"{a:.1f}" for a in r.fibre_angles_deg)
            + f" deg, wall {r.wall_mm:.2f} mm\n"
        )
        if r.role == "anchor":
            txt += (
                f"touches at {r.touch_pressure_kpa:.1f} kPa\ncontact {r.contact_pressure_kpa:.1f} kPa, "
                f"dl {r.extension_at_touch_mm:.2f} mm"
                if r.touches_wall
                else f"NO CONTACT: ro {r.ro_mm:.2f} mm"
            )
        elif r.role == "extender":
            txt += f"stroke {r.stroke_mm:.2f} mm\nwall gap {r.wall_gap_mm:.2f} mm"
        else:
            txt += f"prongs turn {r.prong_rotation_deg:.3f} deg\n(target {r.target_twist_deg:g}), dl "
            txt += f"{r.extension_mm:.2f} mm"
        if r.failures:
            txt += "\nFAILS its requirement"
        ax.text(z, -R - 1.0, txt, fontsize=7.5, va="top", color="k" if not r.failures else "red")
        z += max(ll, l0) + gap
    ax.axhline(R, color="0.3", lw=2.5)
    ax.axhline(-R, color="0.3", lw=2.5)
    ax.text(0, R + 0.3, f"pipe wall, inner radius {R:g} mm", fontsize=8)
    ax.set_xlim(-2, z)
    ax.set_ylim(-R - 9.5, R + 1.5)
    ax.set_aspect("equal")
    ax.set_xlabel("axial position (mm), segments side by side, each pressurised alone")
    ax.set_ylabel("radius (mm)")
    ax.set_title(
        "pipe crawler half-sections: at rest (dashed) and at the segment's operating pressure (filled)",
        fontsize=10,
    )
    x = np.arange(len(results))
    w = 0.27
    P = [r.pressure_kpa for r in results]
    lim = [r.limit_pressure_kpa or r.limit_searched_to_kpa for r in results]
    tch = [r.touch_pressure_kpa or 0.0 for r in results]
    bx.bar(x - w, P, w, label="operating pressure", color="tab:purple")
    bx.bar(x, tch, w, label="anchor touches the wall", color="tab:blue")
    bx.bar(
        x + w,
        lim,
        w,
        label="limit pressure (hatched: none found up to this pressure)",
        color="tab:red",
        alpha=0.6,
        hatch=["" if r.limit_pressure_kpa else "//" for r in results],
    )
    bx.set_xticks(x, [f"{r.name}\n({r.role})" for r in results])
    bx.set_ylabel("pressure (kPa)")
    bx.legend(fontsize=8)
    bx.grid(axis="y", alpha=0.3)
    fig.tight_layout()
    return fig


def plot(crawler, results, out) -> list[Path]:
    """Save :func:`figure` as ``out/crawler.png`` (atomically: complete or absent).

    Parameters
    ----------
    crawler, results
        As for :func:`figure`.
    out : str or Path
        Output folder (created if needed).

    Returns
    -------
    list of Path
        ``[out/crawler.png]``.
    """
    import matplotlib.pyplot as plt  # on use, as in figure: start-up time

    fig = figure(crawler, results)
    try:
        return [save_figure(fig, Path(out) / "crawler.png", dpi=DPI)]
    finally:
        plt.close(fig)
