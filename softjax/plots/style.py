"""One figure style for every softjax plot: sizes, fonts, colours, masked-cell categories, captions.

Colours are the Okabe-Ito palette (distinguishable with every common colour-vision deficiency, and
ordered so neighbours differ in lightness, which survives greyscale printing). Sequential data use
``cividis`` (perceptually uniform, colour-blind safe, monotone in lightness); signed data centred on a
reference use ``PuOr_r`` (a diverging map that stays readable for deuteranopes). Cells without an answer
(a state that is not ``ok``) are never drawn in a colour scale: each cause is its own hatched, grey
category with a legend entry (:data:`MASKS`, :func:`mask_handles`).

Plot functions wrap their drawing in ``with style.context():`` (:func:`context`), which applies
:data:`RC` for the duration only: a Jupyter user's own matplotlib settings are left as they were.
"""

from __future__ import annotations

__all__ = ["PALETTE", "CYCLE", "SEQUENTIAL", "DIVERGING", "RC", "SIZES", "MASKS", "context", "label",
           "caption", "mask_handles", "fmt", "tight_once"]

PALETTE = {
    "black": "#000000",
    "orange": "#E69F00",
    "sky": "#56B4E9",
    "green": "#009E73",
    "yellow": "#F0E442",
    "blue": "#0072B2",
    "vermillion": "#D55E00",
    "purple": "#CC79A7",
}
"""Okabe-Ito colours by name."""
CYCLE = [PALETTE[k] for k in ("blue", "vermillion", "green", "orange", "purple", "sky", "black", "yellow")]
"""Line colour cycle (Okabe-Ito; the yellow last, it is faint on white)."""
SEQUENTIAL = "cividis"
DIVERGING = "PuOr_r"

SIZES = {"single": (6.4, 4.2), "wide": (10.0, 4.2), "tall": (7.0, 8.0), "map": (7.6, 5.4)}
"""Figure sizes in inches: one panel, two panels side by side, stacked panels, a heat map."""

RC = {
    "figure.dpi": 100,
    "savefig.dpi": 150,
    "font.size": 9.5,
    "axes.titlesize": 10.5,
    "axes.labelsize": 9.5,
    "legend.fontsize": 8.0,
    "xtick.labelsize": 8.5,
    "ytick.labelsize": 8.5,
    "axes.grid": True,
    "grid.linewidth": 0.4,
    "grid.alpha": 0.5,
    "lines.linewidth": 1.6,
    "axes.prop_cycle": None,  # set in context() (needs matplotlib's cycler)
    "image.cmap": SEQUENTIAL,
    "legend.frameon": False,
}

MASKS = {
    "beyond_limit": dict(facecolor="white", edgecolor="0.35", hatch="///",
                         label="past the limit point (no equilibrium on the loaded branch)"),
    "not_converged": dict(facecolor="0.72", edgecolor="0.25", hatch="...", label="solve did not converge"),
    "inadmissible": dict(facecolor="0.5", edgecolor="0.15", hatch="xx",
                         label="inadmissible (a stretch not positive, or outside the searched range)"),
    "unstable": dict(facecolor="0.88", edgecolor="0.4", hatch="\\\\\\", label="unstable"),
}
"""Masked-cell categories: matplotlib patch properties and the legend text of each cause."""


def context():
    """``with context():`` -- matplotlib settings of :data:`RC` for the block only."""
    import matplotlib as mpl  # on use: matplotlib costs ~0.5 s of start-up
    from cycler import cycler  # on use: matplotlib costs ~0.5 s of start-up

    rc = dict(RC)
    rc["axes.prop_cycle"] = cycler(color=CYCLE)
    return mpl.rc_context(rc)


def tight_once(fig, **kw):
    """Lay ``fig`` out once, now: ``fig.tight_layout(**kw)`` and then no layout engine.

    ``tight_layout`` leaves a placeholder layout engine on the figure, and ``savefig`` lays out (draws
    without rendering) every figure that has one before drawing it; without the engine a saved figure
    is drawn once.

    Parameters
    ----------
    fig : matplotlib.figure.Figure
        The finished figure.
    **kw
        Passed to ``fig.tight_layout`` (``rect``, ``pad``, ...).

    Returns
    -------
    matplotlib.figure.Figure
        ``fig``.
    """
    fig.tight_layout(**kw)
    fig.set_layout_engine(None)
    return fig


def label(name: str, unit: str | None = None) -> str:
    """Axis or colour-bar label: ``"pressure P (kPa)"``; unit ``None`` or ``""`` for a dimensionless one
    (written ``"(-)"``, so that a missing unit is never an omission)."""
    return f"{name} ({unit or '-'})"


def fmt(value, unit: str, digits: int = 3) -> str:
    """A number with its unit, ``digits`` significant figures: ``fmt(12.5, "kPa") -> "12.5 kPa"``,
    ``fmt(52, "deg") -> "52°"``."""
    text = f"{float(value):.{digits}g}"
    return f"{text}°" if unit == "deg" else f"{text} {unit}"


def caption(ax, lines, loc: str = "lower right"):
    """A caption box of parameter lines inside ``ax`` (``loc`` as for a legend). Returns the artist."""
    from matplotlib.offsetbox import AnchoredText  # on use: matplotlib costs ~0.5 s of start-up

    box = AnchoredText("\n".join(lines), loc=loc, prop=dict(size=7.5), frameon=True, borderpad=0.6)
    box.patch.set(boxstyle="round,pad=0.3", facecolor="white", edgecolor="0.6", alpha=0.92)
    ax.add_artist(box)
    return box


def mask_handles(kinds):
    """Legend handles (patches) for the masked-cell categories ``kinds`` (keys of :data:`MASKS`)."""
    from matplotlib.patches import Patch  # on use: matplotlib costs ~0.5 s of start-up

    return [Patch(**MASKS[k]) for k in kinds]
