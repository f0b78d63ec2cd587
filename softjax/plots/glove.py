"""Figures of a glove design (:class:`softjax.glove.GloveDesign`), mm, equal aspect.

* :func:`plot_finger`: the finger's actuator at its operating pressure (straight segments as lines,
  bending segments as arcs, labelled with their lengths) over the target skeleton (Table B.1 links with
  point joints), tips marked;
* :func:`plot_thumb`: the thumb's plain bending actuator at its operating pressure;
* :func:`plot_twist_thumb`: the twisting thumb's 3-D chain at the operating pressure against its target
  chain and the plain bending thumb (wale 0, the finger rule's lengths), in two orthogonal projections:
  the side view (the base bending plane x-z) and the view along the base axis (y-z, where the twist shows
  as the bending plane turned out of x-z); the chains come from :func:`twist_thumb_chains`;
* :func:`plot_overview`: the flat cutting pattern of every actuator (width x segment lengths; the twisting
  thumb's segments hatched at their top knit's wale angle and labelled "wale +10°") and the side views of
  all of them at pressure over their targets as pale bands (the twisting thumb's 3-D chain and its target
  chain projected on the base bending plane; the plain thumb has no target and no band);
* :func:`plot_width_curve`: the sampled omega(W, P_op(W)) (deg/mm over mm) with the requirements, the chosen
  width, the true maximum and the kink, and the pressures P_op, P_crit (kPa); widths whose state is not ok
  are shaded, never drawn as data.

Call :func:`softjax.plots.use_agg` (or ``matplotlib.use("Agg")``) in scripts and tests first.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from softjax.core import units
from softjax.glove.layout import SIGN, Segment, actuator_curve, skeleton_points
from softjax.plots import style

C_STRAIGHT, C_BEND, C_SKEL = style.PALETTE["blue"], style.PALETTE["orange"], "#9a9a9a"


def _draw_actuator(ax, segments, offset=(0.0, 0.0), labels=True, lw=3.0, legend=True):
    pts, starts = actuator_curve(segments)
    pts = pts + np.asarray(offset)
    ends = starts[1:] + [len(pts) - 1]
    done = set()
    for s, i0, i1 in zip(segments, starts, ends):
        seg = pts[i0:i1 + 1]
        color = C_BEND if s.kind == "bending" else C_STRAIGHT
        lab = None
        if legend and s.kind not in done:
            lab = "bending segment (arc)" if s.kind == "bending" else "straight (stiffened) segment"
            done.add(s.kind)
        ax.plot(seg[:, 0], seg[:, 1], color=color, lw=lw, solid_capstyle="butt", label=lab, zorder=3)
        ax.plot(*seg[0], marker="|", color="k", ms=9, zorder=4)
        if labels:
            mid = seg[len(seg) // 2]
            d = seg[-1] - seg[0]
            n = np.array([-d[1], d[0]]) / (np.linalg.norm(d) + 1e-12)  # left normal (outside of the curl)
            txt = f"{s.name} {s.length_mm:.1f} mm" + (f"\n{s.bend_deg:.0f}°" if s.kind == "bending" else "")
            off = 14.0 if s.kind == "bending" else 9.0
            ax.annotate(txt, mid, mid + off * n, fontsize=7.5, ha="center", va="center", color=color,
                        arrowprops=dict(arrowstyle="-", color=color, lw=0.6), zorder=5)
    return pts


def _style(ax, title):
    ax.set_aspect("equal")
    ax.set_xlabel(style.label("x", "mm"))
    ax.set_ylabel(style.label("y", "mm"))
    ax.grid(True, lw=0.3, alpha=0.5)
    ax.set_title(title, fontsize=10)


def _plot_finger(finger):
    """Figure of one :class:`softjax.glove.FingerDesign`."""
    import matplotlib.pyplot as plt  # on use: matplotlib costs ~0.5 s of start-up

    lay, op, spec = finger.layout, finger.op, finger.spec
    fig, ax = plt.subplots(figsize=(7.5, 6.0))
    sk = skeleton_points(spec.link_lengths_mm, spec.joint_angles_deg)
    ax.plot(sk[:, 0], sk[:, 1], color=C_SKEL, lw=7, alpha=0.45, solid_capstyle="round",
            label="target skeleton (Table B.1)", zorder=1)
    ax.plot(sk[1:-1, 0], sk[1:-1, 1], "o", color="#555555", ms=6, zorder=2,
            label="target joint (MCP, PIP, DIP: bend angle)")
    h = SIGN * units.deg_to_rad(np.concatenate([[0.0], np.cumsum(spec.joint_angles_deg)]))
    for j, (p, name, a) in enumerate(zip(sk[1:-1], spec.joint_names, spec.joint_angles_deg)):
        hm = 0.5 * (h[j] + h[j + 1])  # bisector; its right normal points into the curl
        q = p + 11.0 * np.array([np.sin(hm), -np.cos(hm)])
        ax.text(*q, f"{name.upper()} {a:g}°", fontsize=7.5, color="#444444", ha="center", va="center")
    _draw_actuator(ax, lay.segments)
    ax.plot(*lay.target_tip_mm, "s", mfc="none", mec="k", ms=11, label="target tip", zorder=6)
    ax.plot(*lay.tip_mm, "x", color="crimson", ms=9, mew=2,
            label=f"actuator tip (off by {lay.tip_error_mm:.1e} mm)", zorder=7)
    ax.plot(0, 0, "k>", ms=8, zorder=6, label="base (actuator fixed here)")
    notes = [f"width W = {op.width_mm:.3f} mm, operating pressure P = {op.pressure_kpa:.0f} kPa",
             f"(ballooning pressure P_crit = {op.critical_pressure_kpa:.0f} kPa), "
             f"bend per length ω = {op.omega_deg_per_mm:.4f} °/mm"]
    for d in lay.dropped:
        notes.append(f"dropped {d.name} ({d.length_mm:.2f} mm, below the shortest straight segment) between "
                     f"{'/'.join(n.upper() for n in d.between)}: the bends merged")
    if lay.closure_mm:
        notes.append("tip closure (length added so the tip lands on the target tip): "
                     + ", ".join(f"{k} {v:+.2f} mm" for k, v in lay.closure_mm.items()))
    style.caption(ax, notes, loc="lower left")
    _style(ax, f"{finger.name} finger: textile actuator at {op.pressure_kpa:.0f} kPa over the target")
    allp = np.concatenate([sk, actuator_curve(lay.segments)[0]])
    ax.set_ylim(allp[:, 1].min() - 32.0, 22.0)
    ax.set_xlim(-10.0, allp[:, 0].max() + 28.0)
    ax.legend(loc="center left", fontsize=7.5)
    fig.tight_layout()
    return fig


def _plot_thumb(thumb):
    """Figure of the :class:`softjax.glove.ThumbDesign` (a single arc)."""
    import matplotlib.pyplot as plt  # on use: matplotlib costs ~0.5 s of start-up


    seg = Segment("bending", "thumb", thumb.length_mm, thumb.bend_deg, ())
    fig, ax = plt.subplots(figsize=(5.5, 4.5))
    ax.plot([0, thumb.length_mm], [0, 0], color=C_SKEL, lw=2, ls="--", label="unpressurised (straight)")
    ax.plot(0, 0, "k>", ms=8, zorder=6, label="base (actuator fixed here)")
    _draw_actuator(ax, (seg,), labels=False)
    op = thumb.op
    _style(ax, f"thumb: plain bending actuator, length {thumb.length_mm:g} mm, bends {thumb.bend_deg:.1f}°\n"
               f"width W = {op.width_mm:.3f} mm, pressure P = {op.pressure_kpa:.0f} kPa, "
               f"ω = {op.omega_deg_per_mm:.4f} °/mm")
    ax.set_xlim(-8, thumb.length_mm + 12)
    ax.set_ylim(-thumb.length_mm * 0.9, 15)
    ax.legend(loc="upper right", fontsize=7.5)
    fig.tight_layout()
    return fig


def _twist_segments(tt):
    """The twisting thumb's pieces for the sheet: (layout Segments, wale angle deg per segment)."""

    e, names = tt.twisting, tt.targets.joint_names
    n = len(names)
    segs, wales = [], []
    if len(e.gaps_mm) > n:
        segs.append(Segment("straight", "s0", float(e.gaps_mm[0]), 0.0, ()))
        wales.append(None)
    for j, name in enumerate(names):
        segs.append(Segment("bending", name, float(e.lengths_mm[j]), float(e.bends_deg[j]), (name,)))
        wales.append(float(e.wale_deg[j]))
        segs.append(Segment("straight", f"s{j + 1}", float(e.gaps_mm[j - n]), 0.0, ()))
        wales.append(None)
    return tuple(segs), wales


class ThumbChains(NamedTuple):
    """The chains of :func:`plot_twist_thumb`, each ``(points (m, 3), joints (n, 3))`` mm in the base frame
    of :mod:`softjax.glove.chain` (x the base axis, z the top side, bending towards -z): ``twisting``
    and ``plain`` (the thumbs at the operating pressure, their bending pieces subdivided), ``target``
    (the target chain, :func:`twist_thumb_chains`). ``points[-1]`` is the tip; the joints are the middles
    of the bending pieces."""

    target: tuple
    twisting: tuple
    plain: tuple


def _walk(pieces, n_sub):
    """Walk ``pieces`` [(ell mm, psi rad, tau rad, bending?), ...] from the base frame as
    :func:`softjax.glove.chain.compose` does (each piece the rigid motion :func:`softjax.glove.chain.piece`
    in the frame at its start), every bending piece split into ``n_sub`` (even) equal sub-pieces for the
    drawing: the same helix, exp(xi) = exp(xi / n_sub)^n_sub, so one :func:`piece` per piece. Returns
    (points (m, 3), the bending pieces' middles (n, 3)), mm."""
    from softjax.glove.chain import BASE_FRAME, piece  # on use: not loaded by `import softjax`

    p, R = np.zeros(3), np.array(BASE_FRAME)
    pts, mids = [p], []
    for e, ps, t, bending in pieces:
        m = n_sub if bending else 1
        Rs, ds = (np.asarray(a, float) for a in piece(float(e) / m, float(ps) / m, float(t) / m))
        for k in range(m):
            p, R = p + R @ ds, R @ Rs
            pts.append(p)
            if bending and k + 1 == m // 2:
                mids.append(p)
    return np.array(pts), np.array(mids).reshape(-1, 3)


def _eval_pieces(e, n):
    """The pieces [S_0,] B_1, S_1, ..., B_n, S_n of a :class:`softjax.glove.thumb.ThumbEval` (its lengths,
    gaps, bend and twist per length): the chain of :func:`softjax.glove.thumb.shape`."""
    r = float(units.deg_to_rad(1.0))
    pieces = [(float(e.gaps_mm[0]), 0.0, 0.0, False)] if len(e.gaps_mm) > n else []
    for j in range(n):
        L = float(e.lengths_mm[j])
        pieces.append((L, float(e.omega_deg_per_mm[j]) * r * L,
                       float(e.twist_per_length_deg_per_mm[j]) * r * L, True))
        pieces.append((float(e.gaps_mm[j - n]), 0.0, 0.0, False))
    return pieces


def _target_pieces(targets, lengths_mm):
    """The target chain's pieces: the measures of ``targets`` (links, bends, twists before the joints;
    docs/physics.md section 5.2) built the way they are defined, as the elastomer designs draw them
    (softjax.actuator.chain.measured_pieces): each joint an arc of the given bending length and the
    target bend, the straight piece between two joints the link less half of each arc, turning the frame
    by the twist increment between the joints; the twist before the first joint turns the frame at the
    base (first link from the first joint) or at the end of the leading straight (from the base)."""
    r = float(units.deg_to_rad(1.0))
    ell = [float(v) for v in lengths_mm]
    L = [float(v) for v in targets.links_mm]
    B = [float(v) * r for v in targets.bends_deg]
    T = [float(v) * r for v in targets.twists_deg]
    n = len(B)
    if len(L) == n + 1:
        pieces, between = [(L[0] - 0.5 * ell[0], 0.0, T[0], False)], L[1:-1]
    else:
        pieces, between = [(0.0, 0.0, T[0], False)], L[:-1]
    for k in range(n):
        pieces.append((ell[k], B[k], 0.0, True))
        if k + 1 < n:
            pieces.append((between[k] - 0.5 * ell[k] - 0.5 * ell[k + 1], 0.0, T[k + 1] - T[k], False))
    pieces.append((L[-1] - 0.5 * ell[-1], 0.0, 0.0, False))
    return pieces


def twist_thumb_chains(tt, n_sub=12) -> ThumbChains:
    """The chains drawn for a :class:`softjax.glove.thumb.TwistThumbDesign` (mm, :class:`ThumbChains`).

    The twisting and the plain thumb: their 3-D chains at the operating pressure (helical bending
    pieces, straight gaps), as :func:`softjax.glove.thumb.shape` composes them (tips and joints equal
    ``tt.twisting.tip_mm`` / ``joints_mm``). The target: :func:`_target_pieces` of ``tt.targets``
    (one configuration, the closed one) with the plain thumb's bending lengths (the finger rule's
    psi*_j / omega): a chain whose links, bends and twists are exactly the targets, so the plain thumb
    (links and bends exact, no twist) differs from it only by the missing twist, and a thumb that
    misses the measures walks visibly elsewhere."""
    n = len(tt.targets.bends_deg)
    return ThumbChains(_target_chain(tt, n_sub), _walk(_eval_pieces(tt.twisting, n), n_sub),
                       _walk(_eval_pieces(tt.plain, n), n_sub))


def _target_chain(tt, n_sub=12):
    """The target chain of :func:`twist_thumb_chains`: (points (m, 3), joints (n, 3)) mm."""
    return _walk(_target_pieces(tt.targets, tt.plain.lengths_mm), n_sub)


def _twist_curve(tt, n_sub=12):
    """Points (k, 3) mm along the twisting thumb at pressure (the 3-D chain, pieces subdivided)."""
    return _walk(_eval_pieces(tt.twisting, len(tt.targets.joint_names)), n_sub)[0]


C_TWIST, C_PLAIN = style.PALETTE["vermillion"], style.PALETTE["blue"]


def _plot_twist_thumb(tt):
    """Figure of a :class:`softjax.glove.thumb.TwistThumbDesign` (module docstring)."""
    import matplotlib.pyplot as plt  # on use: matplotlib costs ~0.5 s of start-up

    ch = twist_thumb_chains(tt)
    tg, tw, pl, op = tt.targets, tt.twisting, tt.plain, tt.op
    (tgt, tgt_j), (twp, tw_j), (plp, pl_j) = ch
    allp = np.concatenate([tgt, twp, plp, np.zeros((1, 3))])
    pad = 9.0
    lo, hi = allp.min(0) - pad, allp.max(0) + pad
    views = ((0, "side view: the base bending plane x-z", style.label("x, along the base axis", "mm")),
             (1, "view along the base axis x (y-z, seen from +x): the twist turns the\nbending plane out "
                 "of x-z" + (f" (arc: the target's twist before {tg.joint_names[0].upper()})"
                             if abs(tg.twists_deg[0]) >= 0.5 else ""),
              style.label("y, out of the base bending plane", "mm")))
    fig, axes = plt.subplots(1, 2, figsize=(10.0, 8.0),
                             gridspec_kw={"width_ratios": [hi[0] - lo[0], hi[1] - lo[1]]})
    d_tw, d_pl = (float(np.linalg.norm(p[-1] - tgt[-1])) for p in (twp, plp))
    for ax, (h, title, xlabel) in zip(axes, views):
        ax.plot(tgt[:, h], tgt[:, 2], color=C_SKEL, lw=7, alpha=0.45, solid_capstyle="round", zorder=1,
                gid="target", label="target chain (links, bends, twists of the targets)")
        ax.plot(tgt_j[:, h], tgt_j[:, 2], "o", color="#555555", ms=6, zorder=2, gid="target joints",
                label="target joints (" + ", ".join(n.upper() for n in tg.joint_names) + ")")
        ax.plot(plp[:, h], plp[:, 2], color=C_PLAIN, lw=1.8, ls="--", zorder=3, gid="plain",
                label="plain bending thumb (wale 0)")
        ax.plot(twp[:, h], twp[:, 2], color=C_TWIST, lw=2.6, zorder=4, gid="twisting",
                label="twisting thumb (top-knit wale per segment)")
        ax.plot(tw_j[:, h], tw_j[:, 2], "o", color=C_TWIST, ms=4, zorder=5, gid="twisting joints",
                label="thumbs' joints (middles of the bending segments)")
        ax.plot(pl_j[:, h], pl_j[:, 2], "o", color=C_PLAIN, ms=3.5, zorder=5, gid="plain joints")
        ax.plot(tgt[-1, h], tgt[-1, 2], "s", mfc="none", mec="k", ms=11, mew=1.4, zorder=6,
                gid="target tip", label="target tip")
        ax.plot(twp[-1, h], twp[-1, 2], "x", color=C_TWIST, ms=10, mew=2.2, zorder=7, gid="twisting tip",
                label=f"twisting thumb's tip ({d_tw:.1f} mm from the target tip)")
        ax.plot(plp[-1, h], plp[-1, 2], "+", color=C_PLAIN, ms=11, mew=2.0, zorder=7, gid="plain tip",
                label=f"plain thumb's tip ({d_pl:.1f} mm from the target tip)")
        ax.plot(0, 0, "k>" if h == 0 else "ko", ms=7, zorder=6, gid="base",
                label="base (actuator fixed here, heading +x)")
        ax.set_aspect("equal", adjustable="box")
        ax.set_xlim(lo[h], hi[h])
        ax.set_ylim(lo[2], hi[2])
        ax.set_xlabel(xlabel)
        ax.set_ylabel(style.label("z, towards the top knit at the base" if h == 0 else "z", "mm"))
        ax.grid(True, lw=0.3, alpha=0.5)
        ax.set_title(title, fontsize=9.5)
    # the end view: the base bending plane and the target's, turned by the twist before the first joint
    # (right-handed about +x: counter-clockwise seen from +x)
    t0 = float(units.deg_to_rad(tg.twists_deg[0]))
    if abs(tg.twists_deg[0]) >= 0.5:
        R = 0.3 * float(np.linalg.norm(tgt[-1, 1:]))
        a0 = -0.5 * np.pi  # the base bending direction -n = -z
        arc = np.linspace(a0, a0 + t0, 40)
        axes[1].plot(R * np.cos(arc), R * np.sin(arc), color="0.25", lw=0.9, zorder=2, gid="twist arc")
        am = a0 + 0.8 * t0  # near the target's plane, clear of the thumbs
        axes[1].text(1.3 * R * np.cos(am), 1.3 * R * np.sin(am), f"{tg.twists_deg[0]:+.1f}°", fontsize=7.5,
                     ha="center", va="center", color="0.2", zorder=6)
    lines = ["twisting: " + ", ".join(f"{n.upper()} {L:.1f} mm, wale {w:+.0f}°" for n, L, w in
                                      zip(tg.joint_names, tw.lengths_mm, tw.wale_deg)),
             "plain: wale 0, the finger rule's lengths " + ", ".join(f"{L:.1f}" for L in pl.lengths_mm)
             + " mm (L = ψ*/ω)",
             "target: bends " + ", ".join(f"{b:.1f}" for b in tg.bends_deg) + "°, twists before the joints "
             + ", ".join(f"{t:+.1f}" for t in tg.twists_deg) + "°, links "
             + ", ".join(f"{v:.1f}" for v in tg.links_mm) + " mm",
             "(the target chain's arcs have the plain thumb's bending lengths)"]
    fig.text(0.5, 0.012, "\n".join(lines), ha="center", va="bottom", fontsize=7.5,
             bbox=dict(boxstyle="round,pad=0.4", facecolor="white", edgecolor="0.6"))
    handles, labels = axes[0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="upper center", bbox_to_anchor=(0.5, 0.2), ncol=2, fontsize=7.5,
               frameon=False)
    a, b = tw.errors, pl.errors
    fig.suptitle(f"thumb at the operating pressure P = {op.pressure_kpa:.0f} kPa (width W = "
                 f"{op.width_mm:.3f} mm) against its target (the closed configuration)\n"
                 f"max errors, twisting | plain thumb: twist {a.twist_deg:.1f}° | {b.twist_deg:.1f}°, "
                 f"bend {a.bend_deg:.1f}° | {b.bend_deg:.1f}°, link {a.link_mm:.2f} | {b.link_mm:.2f} mm",
                 fontsize=10.5)
    fig.subplots_adjust(left=0.08, right=0.985, bottom=0.275, top=0.86, wspace=0.16)
    return fig


def _hatch(ax, x, y0, length, width, wale_deg, patch):
    """Hatch lines at the wale angle (deg from the actuator axis, towards +y on the sheet, the top knit
    seen from above) over one segment of the sheet, clipped to its rectangle, and the label."""
    a = np.deg2rad(wale_deg)
    d = np.array([np.cos(a), np.sin(a)])
    nrm = np.array([-d[1], d[0]])
    c = np.array([x + length / 2, y0 + width / 2])
    half = 0.5 * np.hypot(length, width)
    for off in np.arange(-half, half + 1e-9, 2.0):
        p0, p1 = c + off * nrm - half * d, c + off * nrm + half * d
        ln, = ax.plot([p0[0], p1[0]], [p0[1], p1[1]], color="k", lw=0.5, alpha=0.7)
        ln.set_clip_path(patch)
    ax.text(x + length / 2, y0 + width + 1.5, f"wale {wale_deg:+.0f}°", ha="center", va="bottom",
            fontsize=6.5)


def _plot_overview(design):
    """Flat cutting pattern (left) and side views at the operating pressure (right) of the whole glove."""
    import matplotlib.pyplot as plt  # on use: matplotlib costs ~0.5 s of start-up
    from matplotlib.patches import Rectangle  # on use: matplotlib costs ~0.5 s of start-up

    items = [(f.name, f.layout.segments, f.op, None) for f in design.fingers]
    tt = getattr(design, "twist_thumb", None)
    if tt is not None:  # the thumb that is cut: the twisting one, each segment's top wale hatched
        segs, wales = _twist_segments(tt)
        items.append(("thumb", segs, tt.op, wales))
    elif design.thumb is not None:

        t = design.thumb
        items.append(("thumb", (Segment("bending", "thumb", t.length_mm, t.bend_deg, ()),), t.op, None))
    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(13.0, 5.0), gridspec_kw={"width_ratios": [1.15, 1.0]})
    gap = 14.0
    for k, (name, segs, op, wales) in enumerate(items):
        y0 = -k * (op.width_mm + gap)
        x = 0.0
        for i, s in enumerate(segs):
            fc = C_BEND if s.kind == "bending" else C_STRAIGHT
            rect = Rectangle((x, y0), s.length_mm, op.width_mm, fc=fc, ec="k", lw=0.6,
                             alpha=0.85 if s.kind == "bending" else 0.6)
            ax1.add_patch(rect)
            if wales is not None and wales[i] is not None:
                _hatch(ax1, x, y0, s.length_mm, op.width_mm, wales[i], rect)
            ax1.text(x + s.length_mm / 2, y0 + op.width_mm / 2, f"{s.length_mm:.1f}", ha="center",
                     va="center", fontsize=7, color="white" if s.kind == "straight" else "k",
                     bbox=None if wales is None or s.kind != "bending" else
                     {"fc": C_BEND, "ec": "none", "pad": 0.5, "alpha": 0.9})
            x += s.length_mm
        ax1.text(-4, y0 + op.width_mm / 2, name, ha="right", va="center", fontsize=9)
        ax1.text(x + 4, y0 + op.width_mm / 2, f"{x:.1f} mm long,\nwidth W = {op.width_mm:.2f} mm",
                 va="center", fontsize=7)
    ax1.add_patch(Rectangle((0, 0), 0, 0, fc=C_STRAIGHT, alpha=0.6, label="straight (stiffened)"))
    ax1.add_patch(Rectangle((0, 0), 0, 0, fc=C_BEND, alpha=0.85, label="bending"))
    if tt is not None:
        ax1.plot([], [], color="k", lw=0.5, label="top knit's wale direction (thumb)")
    n = len(items)
    ax1.set_xlim(-45, 285)
    ax1.set_ylim(-(n - 1) * (items[0][2].width_mm + gap) - 12, 38)
    _style(ax1, "flat pattern (unpressurised); segment lengths in mm")
    ax1.set_ylabel(style.label("across the sheet", "mm"))
    ax1.legend(loc="upper left", fontsize=8, ncol=2)
    colors = style.CYCLE
    for k, (name, segs, _, wales) in enumerate(items):
        c = colors[k % len(colors)]
        if wales is not None:  # the twisting thumb: its 3-D chain seen from the side (the x-z plane)
            pts = _twist_curve(tt)[:, [0, 2]]
            name = "thumb (twisting; side projection)"
        else:
            pts, _ = actuator_curve(segs)
        ax2.plot(pts[:, 0], pts[:, 1], lw=2.5, color=c, label=name, gid=f"{name.split()[0]} actuator")
        ax2.plot(*pts[-1], "o", color=c, ms=4)
        if wales is not None:  # its target chain (plot_twist_thumb's), the same side projection
            tgt = _target_chain(tt)[0]
            ax2.plot(tgt[:, 0], tgt[:, 2], color=c, lw=6, alpha=0.18, gid="thumb target")
    for f, c in zip(design.fingers, colors):
        sk = skeleton_points(f.spec.link_lengths_mm, f.spec.joint_angles_deg)
        ax2.plot(sk[:, 0], sk[:, 1], color=c, lw=6, alpha=0.18, gid=f"{f.name} target")
    ax2.plot([], [], color="0.5", lw=6, alpha=0.3,
             label="targets (pale bands)" if tt is None else "targets (pale bands; thumb: its target chain)")
    ax2.plot([], [], "o", color="0.3", ms=4, label="actuator tips")
    op0 = items[0][2]
    shared = "shared" if design.shared_width_mm is not None else "per finger"
    title = ("at the operating pressure (lines: actuators, pale bands: their targets)\n"
             f"width {shared}, pressure P = {op0.pressure_kpa:.0f} kPa")
    if tt is not None:
        a, b = tt.twisting.errors, tt.plain.errors
        title += (f"\nthumb max twist error {a.twist_deg:.1f}° (plain {b.twist_deg:.1f}°), "
                  f"bend {a.bend_deg:.1f}° ({b.bend_deg:.1f}°)")
    _style(ax2, title)
    ax2.legend(loc="lower left", fontsize=8)
    fig.suptitle(f"{design.spec.name}", fontsize=11)
    fig.tight_layout()
    return fig


def _not_ok_spans(widths, ok):
    """(start, end) width intervals (mm) of the runs of not-ok samples: each width belongs to its nearest
    sample, so a run spans from the midpoint to the ok sample before it to the midpoint to the ok sample
    after it (or the range's end)."""
    spans, i, n = [], 0, len(widths)
    while i < n:
        if ok[i]:
            i += 1
            continue
        j = i
        while j + 1 < n and not ok[j + 1]:
            j += 1
        a = 0.5 * (widths[i - 1] + widths[i]) if i > 0 else widths[i]
        b = 0.5 * (widths[j] + widths[j + 1]) if j + 1 < n else widths[j]
        spans.append((a, b))
        i = j + 1
    return spans


def _plot_width_curve(design):
    """Figure of the width search of a :class:`softjax.glove.GloveDesign`: omega(W, P_op(W)) (left) and the
    pressures (right) over the width range."""
    import matplotlib.pyplot as plt  # on use: matplotlib costs ~0.5 s of start-up

    c = design.curve
    W = np.array([s.width_mm for s in c])
    ok = np.array([s.ok for s in c], bool)
    om = np.ma.masked_array([s.omega_deg_per_mm if s.ok else 0.0 for s in c], mask=~ok)
    fig, (ax, axp) = plt.subplots(1, 2, figsize=(12.0, 4.6), gridspec_kw={"width_ratios": [1.35, 1.0]})
    ax.plot(W, om, "o-", color="k", ms=3.5, lw=1.4, label=r"$\omega(W, P_\mathrm{op}(W))$, ok states",
            zorder=3)
    for k, (a, b) in enumerate(_not_ok_spans(W, ok)):
        for a_ in (ax, axp):
            a_.axvspan(a, b, color="#bbbbbb", alpha=0.35, lw=0, zorder=0,
                       label="no ok state (unstable, past ballooning or unconverged)"
                       if k == 0 and a_ is ax else None)
    needs = {}
    for f in design.fingers:
        needs.setdefault(round(f.required_omega_deg_per_mm, 9), []).append(f.name)
    colors = ("C0", "C2", "C3", "C4", "C5", "C6")
    for (need, who), col in zip(sorted(needs.items()), colors * 4):
        ax.axhline(need, color=col, ls="--", lw=1.0, label=f"required {need:.4g} °/mm ({', '.join(who)})")
    om_max, W_max, _ = design.max_bend
    ax.plot(W_max, om_max, "*", color="crimson", ms=13, zorder=5,
            label=f"maximum {om_max:.4f} °/mm at W = {W_max:.3f} mm")
    chosen = {}
    for f in design.fingers:
        chosen.setdefault(round(f.op.width_mm, 9), (f.op, []))[1].append(f.name)
    for (_, (op, who)), col in zip(sorted(chosen.items()), ("C1", "C9", "C8", "C7", "C5", "C6") * 4):
        ax.axvline(op.width_mm, color=col, lw=1.0, alpha=0.8)
        ax.plot(op.width_mm, op.omega_deg_per_mm, "D", mfc="white", mec=col, mew=1.8, ms=8, zorder=6,
                label=f"chosen W = {op.width_mm:.3f} mm ({', '.join(who)}): {op.omega_deg_per_mm:.4f} °/mm")
    for a_ in (ax, axp):
        if design.kink_mm is not None:
            a_.axvline(design.kink_mm, color="0.35", ls=":", lw=1.3,
                       label=f"kink W = {design.kink_mm:.3f} mm (m P_crit = P_limit)" if a_ is ax else None)
        a_.set_xlabel(style.label("width W", "mm"))
        a_.grid(True, lw=0.3, alpha=0.5)
        a_.set_xlim(W[0] - 0.05 * (W[-1] - W[0]), W[-1] + 0.05 * (W[-1] - W[0]))
    ax.set_ylabel(style.label("bend per unit length ω", "°/mm"))
    spec = design.spec
    ax.set_title(f"bend at the operating pressure P_op = min({spec.pressure_limit_kpa:g} kPa, "
                 f"{spec.balloon_margin:g} P_crit), {spec.definition} pressure", fontsize=10)
    ax.legend(fontsize=7, loc="best", framealpha=0.85)
    axp.plot(W, [s.critical_pressure_kpa for s in c], "s-", color="C3", ms=3, lw=1.2,
             label=f"ballooning pressure P_crit ({spec.definition} definition)")
    P_op = np.ma.masked_array([s.pressure_kpa for s in c], mask=~ok)
    axp.plot(W, P_op, "o-", color="k", ms=3, lw=1.2, label="operating pressure P_op (ok states)")
    axp.axhline(spec.pressure_limit_kpa, color="k", ls="--", lw=0.8,
                label=f"pressure limit P_limit = {spec.pressure_limit_kpa:g} kPa")
    axp.set_ylabel(style.label("pressure", "kPa"))
    axp.set_title("pressures", fontsize=10)
    axp.legend(fontsize=7, loc="upper right")
    fig.suptitle(f"{spec.name}: width search (requirements '{spec.requirement_set}')", fontsize=10.5)
    fig.tight_layout()
    return fig


def plot_finger(finger):
    """Figure of one :class:`softjax.glove.FingerDesign`: the actuator at its operating pressure over the
    target skeleton, joints by name, every number with its unit."""
    with style.context():
        return _plot_finger(finger)


def plot_thumb(thumb):
    """Figure of the :class:`softjax.glove.ThumbDesign` (a single arc)."""
    with style.context():
        return _plot_thumb(thumb)


def plot_twist_thumb(tt):
    """Figure of a :class:`softjax.glove.thumb.TwistThumbDesign`: the twisting thumb's 3-D chain at the
    operating pressure against its target chain, with the plain bending thumb (dashed), in the side view
    (x-z) and the view along the base axis (y-z); the max errors of both thumbs in the title."""
    with style.context():
        return _plot_twist_thumb(tt)


def plot_overview(design):
    """Flat cutting pattern (left) and side views at the operating pressure (right) of the whole glove."""
    with style.context():
        return _plot_overview(design)


def plot_width_curve(design):
    """Figure of the width search of a :class:`softjax.glove.GloveDesign`: omega(W, P_op(W)) (left) and the
    pressures (right) over the width range."""
    with style.context():
        return _plot_width_curve(design)
