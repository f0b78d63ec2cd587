"""The figures of a finished design: its configurations and its errors (PNG; user units mm, deg).

:func:`figures` draws the configurations (the design's line, :func:`softjax.actuator.chain.polyline`, on
its target drawn the way the measures are defined, :func:`softjax.actuator.chain.measured_line`; the
geometry is :func:`configuration_lines`) and the errors per named link and joint, in the shared style of
:mod:`softjax.plots.style`; :func:`plot` saves them, each PNG atomically (complete or absent).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from softjax.actuator.chain import joint_names, link_names, measured_line, polyline
from softjax.actuator.targets import max_errors
from softjax.core import units
from softjax.io.outputs import save_figure
from softjax.plots import style

#: dots per inch of the saved PNGs
DPI = 110

#: legend labels of the elements of the configuration figures (each drawn line carries its label as ``gid``)
TARGET_LINE = "target (band): its link lengths along the line,\nbend and twist angles, drawn as arcs"
TARGET_REF_LINE = "target (band): the reference design's line\nat the target pressure"
DESIGN_LINE = "design (thin line): the model's followed line"
TARGET_JOINT = "target joint (open circle)"
DESIGN_JOINT = "design joint (dot): middle of a bending segment"
BASE = "base (actuator fixed here)"
TOLERANCE_BAND = "1σ band (ellipse) of joints and tip of the\nfabricated actuators (Monte Carlo)"
TOLERANCE_SAMPLES = "fabricated samples (faint lines)"


def is_planar(problem, sim, tol_deg: float = 1e-6) -> bool:
    """True when neither the targets nor the design twist (every twist below ``tol_deg``): the whole
    motion then lies in the x-z plane and one side view shows all of it."""
    t = problem.targets
    tw = [np.asarray(sim.twists_deg, float), np.asarray(sim.theta_deg, float)]
    if t.twists_deg is not None:
        tw.append(np.asarray(t.twists_deg, float))
    return all(float(np.max(np.abs(a))) < tol_deg if a.size else True for a in tw)


def configuration_lines(problem, sim, reference=None) -> list[dict]:
    """What the configuration figures draw, per configuration (mm).

    Parameters
    ----------
    problem : Problem
        The design problem (actuator, targets).
    sim : Simulation
        The design at its pressures (mm, degrees, kPa).
    reference : Simulation, optional
        A design that defines the target (e.g. the published design at the target pressures,
        :func:`softjax.actuator.targets.simulate`): the target is then its line and joints. Default: the
        target measures drawn as they are defined (:func:`softjax.actuator.chain.measured_line`, with the
        design's bending-segment line lengths as arc lengths), so a design with zero error coincides
        with its target.

    Returns
    -------
    list of dict
        ``pressure_kpa``, ``design_line`` (m, 3), ``design_joints`` (nj, 3), ``target_line``,
        ``target_joints``.
    """
    act, t = problem.actuator, problem.targets
    tw_t = np.asarray(t.twists_deg) if t.twists_deg is not None else None
    out = []
    for c in range(t.n):
        psi, theta = units.deg_to_rad(sim.psi_deg[c]), units.deg_to_rad(sim.theta_deg[c])
        d = {"pressure_kpa": sim_p(problem, sim, c),
             "design_line": polyline(act, sim.ell_mm[c], psi, theta),
             "design_joints": np.asarray(sim.pose.joints[c], float)}
        if reference is not None:
            rp, rt = units.deg_to_rad(reference.psi_deg[c]), units.deg_to_rad(reference.theta_deg[c])
            d["target_line"] = polyline(act, reference.ell_mm[c], rp, rt)
            d["target_joints"] = np.asarray(reference.pose.joints[c], float)
        else:
            d["target_line"], d["target_joints"] = measured_line(
                act, sim.ell_mm[c], t.links_mm[c], t.bends_deg[c], None if tw_t is None else tw_t[c])
        out.append(d)
    return out


def _max_error_lines(problem, sim, rounded=None) -> list[str]:
    """Caption lines: the largest errors of the exact design and (``rounded``, a Simulation) of the
    fabrication-rounded recipe, each named."""
    out = [f"largest |design − target| over {problem.targets.n} configurations:"]
    for label, s in (("exact design", sim), ("rounded recipe (as built)", rounded)):
        if s is None:
            continue
        mx = max_errors(problem, s)
        line = (f"{label}: link length {style.fmt(mx.link_mm, 'mm', 2)}, "
                f"bend angle {style.fmt(mx.bend_deg, 'deg', 2)}")
        if mx.twists:
            line += f", twist angle {style.fmt(mx.twist_deg, 'deg', 2)}"
        out.append(line)
    return out


def _ellipse(points, n: int = 48):
    """The 1-sigma ellipse (n + 1, 2) of 2-D sample points (s, 2): mean + chol(cov) (cos t, sin t)."""
    P = np.asarray(points, float)
    if P.shape[0] < 3:
        return None
    c = np.cov(P.T) + 1e-12 * np.eye(2)
    w, V = np.linalg.eigh(c)
    t = np.linspace(0.0, 2.0 * np.pi, n + 1)
    return P.mean(0) + (np.stack([np.cos(t), np.sin(t)], 1) * np.sqrt(np.maximum(w, 0.0))) @ V.T


def _draw_bands(ax, bands, colors, axes_ij):
    """Tolerance bands (see :func:`figures`) on ``ax``: faint sample lines and, in 2-D, the 1-sigma
    ellipse of every joint and the tip."""
    for c, b in enumerate(bands):
        col = colors[c]
        for ln in b["lines"]:
            ax.plot(*(ln[:, i] for i in axes_ij), color=col, lw=0.5, alpha=0.18, zorder=2,
                    gid=TOLERANCE_SAMPLES)
        if len(axes_ij) == 2:
            i, j = axes_ij
            for k in range(b["points"].shape[1] if b["points"].ndim == 3 else 0):
                e = _ellipse(b["points"][:, k][:, [i, j]])
                if e is not None:
                    ax.plot(e[:, 0], e[:, 1], color=col, lw=1.0, ls="--", zorder=4, gid=TOLERANCE_BAND)


def _merge_equal_joints(group, built, target):
    """One bar group for joints whose twists (target, design and rounded recipe) are all the same:
    with no twisting segment between them each carries the twist of the segments before it, and
    three identical groups would say nothing more. Returns the (possibly merged) group and built."""
    e, q, unit, labels, what_ = group
    cols = [e] + [target] + ([built] if built is not None else [])
    same = [j for j in range(e.shape[1])
            if all(np.allclose(c[:, j], c[:, 0], rtol=1e-12, atol=1e-12) for c in cols)]
    if e.shape[1] < 2 or len(same) != e.shape[1]:
        return group, built
    merged = (e[:, :1], q, unit, [" = ".join(labels) + "\n(one twist: no twisting segment between them)"],
              what_)
    return merged, None if built is None else built[:, :1]


def _legend_handles(colors, lines, reference, bands=None, ellipses=True):
    """Legend entries of the configuration figures; ``ellipses``: the view draws the 1-sigma ellipses
    of :func:`_draw_bands` (the 2-D views; the 3-D view draws only the sample lines)."""
    from matplotlib.lines import Line2D  # matplotlib only when drawing (start-up time)

    h = [Line2D([], [], color=colors[c], lw=2.2,
                label=f"configuration {c + 1}: P = {d['pressure_kpa']:.1f} kPa") for c, d in enumerate(lines)]
    h += [Line2D([], [], color="0.45", lw=7, alpha=0.3, solid_capstyle="round",
                 label=TARGET_REF_LINE if reference is not None else TARGET_LINE),
          Line2D([], [], color="0.2", lw=1.4, label=DESIGN_LINE),
          Line2D([], [], ls="none", marker="o", ms=9, mfc="none", mec="0.2", mew=1.3, label=TARGET_JOINT),
          Line2D([], [], ls="none", marker="o", ms=3.5, color="0.2", label=DESIGN_JOINT),
          Line2D([], [], ls="none", marker=">", ms=8, color="k", label=BASE)]
    if bands is not None:
        h += [Line2D([], [], color="0.2", lw=1.0, ls="--", label=TOLERANCE_BAND)] if ellipses else []
        h += [Line2D([], [], color="0.2", lw=0.5, alpha=0.4, label=TOLERANCE_SAMPLES)]
    return h


def _legend_column(fig, rect, handles, caption):
    """A column of ``fig`` (an axes without frame at ``rect``) holding the legend and the caption."""
    lax = fig.add_axes(rect)
    lax.axis("off")
    lax.legend(handles=handles, loc="upper left", borderaxespad=0.0)
    style.caption(lax, caption, loc="lower left")
    return lax


def _draw_configurations(ax, lines, colors, axes_ij, names):
    """Target bands, design lines and both sets of joints of every configuration on ``ax``; ``axes_ij``
    (i, j[, k]) the coordinates drawn (0 x, 1 y, 2 z)."""
    for c, d in enumerate(lines):
        col = colors[c]
        T, D = d["target_line"], d["design_line"]
        ax.plot(*(T[:, i] for i in axes_ij), color=col, lw=7, alpha=0.3, solid_capstyle="round", zorder=1,
                gid=TARGET_REF_LINE if d.get("reference") else TARGET_LINE)
        ax.plot(*(D[:, i] for i in axes_ij), color=col, lw=1.4, zorder=3, gid=DESIGN_LINE)
        ax.plot(*(d["target_joints"][:, i] for i in axes_ij), ls="none", marker="o", ms=9, mfc="none",
                mec=col, mew=1.3, zorder=4, gid=TARGET_JOINT)
        ax.plot(*(d["design_joints"][:, i] for i in axes_ij), ls="none", marker="o", ms=3.5, color=col,
                zorder=5, gid=DESIGN_JOINT)
    ax.plot(*([0.0] for _ in axes_ij), ls="none", marker=">", ms=8, color="k", zorder=6, gid=BASE)
    if names is not None and len(axes_ij) == 2:  # joint names at the first (least bent) configuration
        i, j = axes_ij
        for name, p in zip(names, lines[0]["target_joints"]):
            ax.annotate(name, (p[i], p[j]), xytext=(0, 9), textcoords="offset points", ha="center",
                        va="bottom", fontsize=8, fontweight="bold", color="0.15", zorder=7)


def figures(problem, sim, reference=None, title: str | None = None, bands=None, rounded=None) -> list:
    """The figures of a finished design, not saved.

    The target of every configuration is drawn as what it is (:func:`configuration_lines`): its link
    lengths measured along the followed line, its bend angles as arcs and its twists as turns of the
    bending plane (or, with ``reference``, that design's line), as a broad pale band; the design's line
    is a thin line of the same colour on top, so a design that meets its targets lies inside the band
    and one that misses leaves it. Target joints are open circles, the design's joints dots inside them.

    Parameters
    ----------
    problem : softjax.actuator.problem.Problem
        The design problem (actuator and targets).
    sim : softjax.actuator.targets.Simulation
        The simulation at the optimised pressures (mm, degrees).
    reference : Simulation, optional
        A design that defines the targets (see :func:`configuration_lines`).
    title : str, optional
        Name of the design, for the titles.
    bands : list of dict, optional
        Fabrication scatter per configuration (:func:`softjax.plots.tolerance.sample_chains`:
        ``points`` (s, n_joints + 1, 3) joints and tip of feasible Monte Carlo samples, ``lines`` a few
        sample lines, mm): drawn as faint lines and, in the 2-D views, dashed 1-sigma ellipses.
    rounded : Simulation, optional
        The fabrication-rounded recipe at the same pressures (:func:`softjax.actuator.run.evaluate_rounded`):
        its errors are drawn in ``errors.png`` (black diamonds on the exact design's bars) and named
        in the captions next to the exact design's, since the rounded recipe is what gets built.

    Returns
    -------
    list of (str, matplotlib.figure.Figure)
        ``("configurations_3d.png", fig)`` (the followed line in 3-D, mm), ``("configurations_2d.png",
        fig)`` (a planar design: one side view x-z; a design that twists: side view x-z and top view x-y,
        mm) and ``("errors.png", fig)`` (design - target per link, mm, and per joint, degrees, by name).
        Each is laid out already (:func:`softjax.plots.style.tight_once`), so saving it draws it once.
        The caller saves and closes them (:func:`plot` does both).
    """
    import matplotlib.pyplot as plt  # the backend is the caller's (the CLI selects Agg)

    act, t = problem.actuator, problem.targets
    name = title or "design"
    lines = configuration_lines(problem, sim, reference)
    for d in lines:
        d["reference"] = reference is not None
    colors = [style.CYCLE[c % (len(style.CYCLE) - 1)] for c in range(t.n)]  # no yellow
    names = joint_names(act)
    planar = is_planar(problem, sim)
    handles = _legend_handles(colors, lines, reference, bands)
    caption = _max_error_lines(problem, sim, rounded)
    what = "a design that meets its targets lies inside the bands, its dots inside the circles"
    pts = np.vstack([d[k] for d in lines for k in ("target_line", "design_line")] + [np.zeros((1, 3))])
    figs = []
    with style.context():
        # --- 3-D
        fig = plt.figure(figsize=(10.5, 6.4))
        ax = fig.add_axes((0.0, 0.02, 0.62, 0.86), projection="3d")
        _draw_configurations(ax, lines, colors, (0, 1, 2), None)
        if bands is not None:
            _draw_bands(ax, bands, colors, (0, 1, 2))
        ax.set_xlabel(style.label("x", "mm"))
        ax.set_ylabel(style.label("y", "mm"))
        ax.set_zlabel(style.label("z", "mm"))
        _equal3d(ax, pts)
        ax.set_box_aspect((1, 1, 1))
        ax.view_init(elev=18, azim=-62)
        fig.suptitle(f"{name}: {act.follow} line in 3-D at the {t.n} configuration pressures\n{what}")
        _legend_column(fig, (0.62, 0.06, 0.37, 0.82),
                       _legend_handles(colors, lines, reference, bands, ellipses=False), caption)
        figs.append(("configurations_3d.png", fig))
        # --- side view (planar) or side and top views (a design that twists)
        views = [((0, 2), "side view (x–z): the bending plane")]
        if not planar:
            views.append(((0, 1), "top view (x–y): the twist turns the bending plane out of x–z"))
        fig, axs = plt.subplots(1, len(views) + 1, figsize=(10.5 if planar else 15.0, 6.0), squeeze=False,
                                width_ratios=[1.0] * len(views) + [0.62 if planar else 0.5])
        for ax, ((i, j), vname) in zip(axs[0], views):
            _draw_configurations(ax, lines, colors, (i, j), names)
            if bands is not None:
                _draw_bands(ax, bands, colors, (i, j))
            ax.set_aspect("equal", adjustable="datalim")
            ax.set_xlabel(style.label("x", "mm"))
            ax.set_ylabel(style.label("zy"[j == 1], "mm"))
            ax.set_title(vname)
        lax = axs[0][-1]
        lax.axis("off")
        lax.legend(handles=handles, loc="upper left", borderaxespad=0.0)
        style.caption(lax, caption, loc="lower left")
        fig.suptitle(f"{name}: {act.follow} line at the {t.n} configuration pressures\n{what}"
                     + ("\n(planar: no segment twists, so one side view shows the whole motion)"
                        if planar else ""))
        style.tight_once(fig)
        figs.append(("configurations_2d.png", fig))
        # --- errors per link and per joint, by name
        def errs(s):
            out = [s.links_mm - np.asarray(t.links_mm), s.bends_deg - np.asarray(t.bends_deg)]
            if t.twists_deg is not None:
                out.append(s.twists_deg - np.asarray(t.twists_deg))
            return out

        groups = [(e, q, unit, lab, w_) for e, (q, unit, lab, w_) in zip(errs(sim), [
            ("link length", "mm", link_names(act), "link"), ("bend angle", "°", names, "joint"),
            ("twist angle", "°", names, "joint")])]
        built = errs(rounded) if rounded is not None else [None] * len(groups)
        if t.twists_deg is not None:  # joints that share one twist (no twisting segment between them)
            groups[2], built[2] = _merge_equal_joints(groups[2], built[2], np.asarray(t.twists_deg))
        fig, axs = plt.subplots(1, len(groups), figsize=(4.6 * len(groups) + 1.6, 4.2), squeeze=False)
        axs = axs[0]
        for ax, (e, q, unit, labels, what_), eb in zip(axs, groups, built):
            n = e.shape[1]
            wdt = 0.8 / t.n
            for c in range(t.n):
                xs = np.arange(n) + (c - (t.n - 1) / 2) * wdt
                ax.bar(xs, e[c], wdt, color=colors[c], label=f"configuration {c + 1}: P = "
                       f"{lines[c]['pressure_kpa']:.1f} kPa (bar: exact design)")
                if eb is not None:
                    ax.plot(xs, eb[c], "D", color="k", ms=4,
                            label="rounded recipe, as built" if c == 0 else None)
            ax.axhline(0.0, color="k", lw=0.8)
            ax.set_xticks(np.arange(n), labels)
            ax.set_xlabel(what_)
            ax.set_ylabel(style.label(f"{q} error, design − target", "deg" if unit == "°" else unit))
            u_ = "deg" if unit == "°" else unit
            big = float(np.max(np.abs(e))) if e.size else 0.0
            title = f"{q}: largest |error| {style.fmt(big, u_, 2)} (exact)"
            if eb is not None:
                big_b = float(np.max(np.abs(eb))) if eb.size else 0.0
                title = (f"{q}: largest |error|\nexact {style.fmt(big, u_, 2)}, "
                         f"rounded recipe {style.fmt(big_b, u_, 2)}")
                big = max(big, big_b)
            ax.set_ylim(-1.25 * big - 1e-12, 1.25 * big + 1e-12)
            ax.set_title(title)
            ax.grid(axis="x", visible=False)
        fig.legend(*axs[0].get_legend_handles_labels(), loc="lower center",
                   ncol=min(t.n + (rounded is not None), 3))
        fig.suptitle(f"{name}: design − target per link and joint, at each configuration pressure")
        style.tight_once(fig, rect=(0.0, 0.1, 1.0, 1.0))
        figs.append(("errors.png", fig))
    return figs


def plot(problem, sim, out, reference=None, title: str | None = None, bands=None,
         rounded=None) -> list[Path]:
    """Save :func:`figures` into the folder ``out`` (each PNG atomically: complete or absent).

    Parameters
    ----------
    problem, sim, reference, title, bands, rounded
        As for :func:`figures`.
    out : str or Path
        Output folder (created if needed).

    Returns
    -------
    list of Path
        configurations_3d.png, configurations_2d.png and errors.png in ``out``.
    """
    import matplotlib.pyplot as plt  # matplotlib only when drawing (start-up time)

    figs = figures(problem, sim, reference, title, bands, rounded)
    try:
        return [save_figure(fig, Path(out) / name, dpi=DPI) for name, fig in figs]
    finally:
        for _, fig in figs:
            plt.close(fig)


def sim_p(problem, sim, c):
    """The pressure of configuration ``c``, kPa (NaN when ``sim`` carries no pressures)."""
    return float(sim.pressures_kpa[c]) if hasattr(sim, "pressures_kpa") else float("nan")


def _equal3d(ax, pts):
    """Equal axis limits in 3-D: a cube around ``pts`` (n, 3), mm."""
    c = 0.5 * (pts.max(0) + pts.min(0))
    r = 0.5 * np.max(pts.max(0) - pts.min(0))
    ax.set_xlim(c[0] - r, c[0] + r)
    ax.set_ylim(c[1] - r, c[1] + r)
    ax.set_zlim(c[2] - r, c[2] + r)
