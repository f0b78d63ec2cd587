"""The figure of a recording and the targets taken from it (like the source's A.17).

:func:`plot_targets`: one panel per measure against time (link lengths, mm; bend angles, deg; the thumb's
twist, deg): raw values (from the unsmoothed positions) as small grey dots, the smoothed curves as lines,
the closing stroke shaded, and the selected configurations as numbered markers on vertical lines at their
times; a fourth panel shows the digit's smoothed sensor positions at the selected configurations (side
view x-z, mm, equal aspect), with the raw positions of those times as dots.

Call :func:`softjax.plots.use_agg` (or ``matplotlib.use("Agg")``) in scripts and tests first.
"""

from __future__ import annotations

import numpy as np

from softjax.motion.measures import MotionTargets
from softjax.plots import style

__all__ = ["plot_targets"]


def _names(sensors, first_link):
    links = [f"{a}-{b}" for a, b in zip(sensors[:-1], sensors[1:])]
    joints = list(sensors[1:-1]) if first_link == "base" else list(sensors[:-1])
    return links, joints


def plot_targets(mt: MotionTargets, title: str = ""):
    """Figure of :class:`softjax.motion.MotionTargets` (see the module docstring)."""
    with style.context():
        return _plot_targets(mt, title)


def _plot_targets(mt: MotionTargets, title: str = ""):
    import matplotlib.pyplot as plt  # on use: matplotlib costs ~0.5 s of start-up

    rec = mt.recording
    link_names, joint_names = _names(rec.sensors, mt.first_link)
    thumb = mt.twists_deg is not None
    n_rows = 4 if thumb else 3
    fig, axes = plt.subplots(n_rows, 1, figsize=(9.0, 2.6 * n_rows + 1.0),
                             gridspec_kw={"height_ratios": [1] * (n_rows - 1) + [1.3]})
    t = rec.time_s
    colors = style.CYCLE

    def series(ax, raw, smooth, sel, names, unit, what):
        for j, name in enumerate(names):
            c = colors[j % len(colors)]
            ax.plot(t, raw[:, j], ".", ms=1.6, color="0.6", zorder=1,
                    label="raw (unsmoothed positions)" if j == 0 else None)
            ax.plot(t, smooth[:, j], "-", lw=1.4, color=c, label=f"{name}", zorder=2)
            ax.plot(mt.time_s, sel[:, j], "o", ms=6, mfc="white", mec=c, mew=1.6, zorder=4,
                    label="selected configurations (numbered)" if j == len(names) - 1 else None)
        ax.axvspan(*sorted(mt.stroke_s), color="0.93", zorder=0, label="closing stroke")
        for k, tk in enumerate(mt.time_s):
            ax.axvline(tk, color="k", lw=0.6, ls=":", zorder=3)
            ax.annotate(f"{k + 1}", (tk, 1.0), xycoords=("data", "axes fraction"), ha="center",
                        va="bottom", fontsize=8)
        ax.set_ylabel(style.label(what, unit))
        ax.grid(True, lw=0.3, alpha=0.5)
        ax.legend(fontsize=7, loc="center left", bbox_to_anchor=(1.0, 0.5), frameon=False)

    series(axes[0], mt.raw.links_mm, mt.smoothed.links_mm, mt.joint_links_mm, link_names, "mm",
           "link length")
    series(axes[1], mt.raw.bends_deg, mt.smoothed.bends_deg, mt.bends_deg, joint_names, "deg", "bend angle")
    if thumb:
        series(axes[2], mt.raw.twist_deg[:, None], mt.smoothed.twist_deg[:, None], mt.twists_deg[:, :1],
               ["twist (plane fit)"], "deg", "twist")
    axes[n_rows - 2].set_xlabel(style.label("time t", "s"))
    for ax in axes[: n_rows - 1]:
        ax.set_xlim(t[0], t[-1])

    ax = axes[-1]
    for k in range(len(mt.time_s)):
        c = plt.get_cmap(style.SEQUENTIAL)(0.85 * k / max(1, len(mt.time_s) - 1))
        p = mt.points_mm[k]
        ax.plot(p[:, 0], p[:, 2], "-o", color=c, ms=4, lw=1.6, label=f"configuration {k + 1} "
                f"({mt.time_s[k]:.2f} s)")
        i = int(np.argmin(np.abs(t - mt.time_s[k])))
        ax.plot(rec.points_mm[i, :, 0], rec.points_mm[i, :, 2], ".", color="0.5", ms=3, zorder=1)
    ax.plot([], [], ".", color="0.5", label="raw positions (nearest sample)")
    ax.set_aspect("equal")
    ax.set_xlabel(style.label("x", "mm"))
    ax.set_ylabel(style.label("z", "mm"))
    ax.grid(True, lw=0.3, alpha=0.5)
    ax.set_title("smoothed sensor positions at the selected configurations (side view)", fontsize=9)
    ax.legend(fontsize=7, loc="center left", bbox_to_anchor=(1.0, 0.5), frameon=False)
    head = title or f"targets from {rec.source}"
    fig.suptitle(f"{head}\nSavitzky-Golay window {mt.window} samples, order {mt.order}; "
                 f"{len(mt.time_s)} configurations equally spaced in joint-angle arc length;\n"
                 f"line offset {mt.offset_mm:g} mm; link lengths in mm, angles in degrees", fontsize=9)
    fig.tight_layout()
    return fig
