"""Figures of the crawler gait: the gait diagram (PNG) and the worm in its pipe (GIF).

Both draw :func:`softjax.crawler.gait.timeline` (exact phase ends, linear in between).
"""

from __future__ import annotations

import numpy as np

from softjax.plots import style

__all__ = ["gait_figure", "write_animation", "DPI", "GIF_DPI"]

DPI = 130
GIF_DPI = 80
ROLE_COLOUR = {"anchor": style.PALETTE["blue"], "extender": style.PALETTE["orange"],
               "rotator": style.PALETTE["green"]}
_LABELS = ("1 rear anchor", "2 extender", "3 front anchor", "4 rotator")


def _slip_spans(tl):
    """(t0, t1) of every phase in which an engaged anchor slips."""
    t = tl.ends_t
    dt = t[0] if len(t) else 1.0
    return [(tt - dt, tt) for tt, s in zip(t, tl.ends_slipping, strict=True) if s]


def gait_figure(tl, info, title: str):
    """Gait diagram: segment pressures (kPa) over time (top); rear and front end positions (mm), slip
    phases shaded (bottom).

    Parameters
    ----------
    tl : softjax.crawler.gait.Timeline
        :func:`softjax.crawler.gait.timeline`.
    info : softjax.crawler.plan.GaitEvaluation
        :func:`softjax.crawler.plan.evaluate` of the same design (the caption's numbers).
    title : str
        The figure's title.

    Returns
    -------
    matplotlib.figure.Figure
    """
    import matplotlib.pyplot as plt  # on use: importing this module stays cheap (start-up time)

    with style.context():
        fig, (a1, a2) = plt.subplots(2, 1, figsize=style.SIZES["tall"], sharex=True,
                                     gridspec_kw=dict(height_ratios=[1, 1.3]))
        for k, ls in enumerate(("-", "--", "-.", ":")):
            a1.plot(tl.t, tl.pressure_kpa[:, k], ls=ls, lw=2.2 - 0.3 * k, label=_LABELS[k])
        a1.set_ylabel(style.label("segment pressure", "kPa"))
        a1.legend(loc="upper right", ncol=2)
        a1.set_title(title)
        n6 = 6
        top = float(np.max(tl.pressure_kpa))
        for i in range(min(n6, len(tl.ends_t))):
            a1.text(tl.ends_t[i] - 0.5 * tl.ends_t[0], -0.06 * top,
                    tl.ends_phase[i].replace(" ", "\n"), rotation=90, ha="center", va="top", fontsize=6.5)
        a1.set_ylim(-0.45 * top, 1.3 * top)
        worm = float(np.sum(tl.lengths[0]))
        a2.plot(tl.t, tl.x_rear, label="rear end")
        a2.plot(tl.t, tl.x_front - worm, label=f"front end - {worm:g} mm (the worm at rest)")
        a2.plot(tl.ends_t, tl.ends_rear, "o", ms=2.5, color=style.CYCLE[0])
        a2.plot(tl.ends_t, tl.ends_front - worm, "o", ms=2.5, color=style.CYCLE[1])
        spans = _slip_spans(tl)
        for i, (t0, t1) in enumerate(spans):
            a2.axvspan(t0, t1, color=style.PALETTE["vermillion"], alpha=0.15,
                       label="anchor slips" if i == 0 else None)
        a2.set_xlabel(style.label("time (1 s per phase)", "s"))
        a2.set_ylabel(style.label("end position along the pipe", "mm"))
        a2.legend(loc="lower right")
        ms = info.slip_friction
        style.caption(a2, [f"distance per cycle {info.distance_per_cycle_mm:.3f} mm",
                           f"free stroke {info.extender.free_stroke_mm:.3f} mm, blocked force "
                           f"{info.extender.blocked_force_n:.3f} N",
                           f"holding force {info.anchors[0].holding_force_n:.3f} N at friction "
                           f"{info.friction:g}" + (f" (slips below {ms:.3f})" if ms else ""),
                           f"prong twist {info.final_prong_twist_deg:.1f}°; "
                           f"{'no slip' if not spans else f'{len(spans)} slip phase(s)'}"], loc="upper left")
        fig.tight_layout()
    return fig


def _frame_indices(n, frames):
    return np.unique(np.linspace(0, n - 1, min(frames, n)).round().astype(int))


def write_animation(tl, mech, setup, path, pressures_kpa, frames: int = 40, fps: int = 6,
                    dpi: int = GIF_DPI):
    """Side view of the worm in its pipe as a GIF (matplotlib PillowWriter), ``frames`` frames.

    Segments are rectangles of their current length and diameter (anchors pressed to the wall when
    touching, others at their current free diameter, interpolated with the pressure); the prongs turn
    in the final phase, with the prong angle in degrees.

    Returns
    -------
    list of int
        The timeline indices drawn (frame order).
    """
    # matplotlib on use: importing this module stays cheap (start-up time)
    import matplotlib.pyplot as plt
    from matplotlib.animation import FuncAnimation, PillowWriter
    from matplotlib.patches import Rectangle

    R = float(setup.R)
    Ro = float(setup.base2.Ri + setup.base2.wall + setup.base2.fibre_layer)
    ro_full = np.array([min(float(mech.ro_anchor[0]), R), float(mech.ro_ext),
                        min(float(mech.ro_anchor[1]), R), float(mech.ro_rot)])
    Pk = np.maximum(np.asarray(pressures_kpa, float), 1e-12)
    twist = float(np.degrees(mech.twist_rot))
    idx = _frame_indices(len(tl.t), frames)
    x_lo = float(np.min(tl.x_rear)) - 8.0
    x_hi = float(np.max(tl.x_front)) + 14.0
    roles = ("anchor", "extender", "anchor", "rotator")
    with style.context():
        fig, ax = plt.subplots(figsize=(7.5, 2.4))
        ax.set_xlim(x_lo, x_hi)
        ax.set_ylim(-R - 3.0, R + 3.0)
        ax.set_aspect("equal")
        ax.grid(False)
        for y in (R, -R):
            ax.axhline(y, color="0.2", lw=1.2)
        ax.axhspan(R, R + 3.0, color="0.85")
        ax.axhspan(-R - 3.0, -R, color="0.85")
        ax.set_xlabel(style.label("position along the pipe", "mm"))
        ax.set_ylabel(style.label("radius", "mm"))
        rects = [ax.add_patch(Rectangle((0, -Ro), 1.0, 2 * Ro, color=ROLE_COLOUR[r], alpha=0.85, ec="k",
                                        lw=0.6)) for r in roles]
        prongs = [ax.plot([], [], color="k", lw=2.0)[0] for _ in range(2)]
        text = ax.text(0.0, 1.04, "", transform=ax.transAxes, va="bottom", fontsize=7.5)
        fig.tight_layout(rect=(0, 0, 1, 0.86))

        def draw(n):
            i = idx[n]
            x = float(tl.x_rear[i])
            frac = tl.pressure_kpa[i] / Pk
            for k, rc in enumerate(rects):
                ln = float(tl.lengths[i, k])
                r = Ro + frac[k] * (ro_full[k] - Ro)
                rc.set_bounds(x, -r, ln, 2 * r)
                x += ln
            phi = tl.prong_fraction[i] * twist
            rp = 0.7 * float(ro_full[3] if frac[3] > 0 else Ro)
            for s, pl in zip((1.0, -1.0), prongs, strict=True):
                y = s * rp * np.cos(np.radians(phi))
                pl.set_data([x, x + 5.0], [y, y])
            text.set_text(f"t = {tl.t[i]:.2f} s  {tl.phase[i]}"
                          + ("  (anchor slips)" if tl.slipping[i] else "")
                          + f"\nrear {tl.x_rear[i]:.2f} mm, front {tl.x_front[i]:.2f} mm, "
                          f"prong angle {phi + 0.0:.1f}°")
            return (*rects, *prongs, text)

        anim = FuncAnimation(fig, draw, frames=len(idx), blit=False)
        anim.save(str(path), writer=PillowWriter(fps=fps), dpi=dpi)
        plt.close(fig)
    return [int(i) for i in idx]
