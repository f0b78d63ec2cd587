"""The glove design (docs/physics.md section 6, thesis B.5): each finger's requirement, its narrowest width
(:class:`softjax.glove.designer.TextileDesigner`), the segment layout, the thumb; :func:`design_glove`.

* Requirement of a finger, ``bending_length_rule = "fixed"`` (default): omega_req = max_j psi_j / L_max,j,
  L_max,j the largest bending segment that fits over joint j (per joint, per finger or glove-wide in the
  file; the max names the governing joint). ``bending_length_rule = "source"`` (thesis B.5): omega_req is
  given (file key ``bend_per_length_deg_per_mm``, the same for every finger) and the maximum bending
  length follows from it, L_max = ceil(largest required angle / omega at the pressure limit) in whole mm
  (:func:`source_max_lengths`: per joint name over all fingers, and glove-wide).
* ``shared_width``: every finger on one sheet gets W = max of the per-finger widths (one omega for all).
* The thumb: a plain bending actuator of the file's length at the glove's (or the narrowest) width; with
  thumb twist targets also the twisting thumb (:mod:`softjax.glove.thumb`: per-segment wale angles and
  lengths by least squares, at the same width and operating pressure).
"""

from __future__ import annotations

import math
import time
from typing import NamedTuple

import numpy as np

from softjax import textile as tx
from softjax.core.optim import Heartbeat
from softjax.glove.designer import WIDTH_SAMPLES, GloveDesignError, OperatingPoint, TextileDesigner
from softjax.glove.layout import Layout, layout

__all__ = ["FingerDesign", "ThumbDesign", "GloveDesign", "GloveTiming", "designer_for", "required_bend",
           "source_max_lengths", "design_glove"]


class FingerDesign(NamedTuple):
    """name; required_omega_deg_per_mm and governing_joint; own (narrowest) OperatingPoint; op: the
    OperatingPoint used (= own, or the shared width's); layout (:class:`softjax.glove.layout.Layout`);
    spec (:class:`softjax.glove.file.FingerSpec`); max_bending_lengths_mm (n,): the largest bending
    segment allowed over each joint (mm; the file's for rule "fixed", derived for rule "source")."""

    name: str
    required_omega_deg_per_mm: float
    governing_joint: str
    own: OperatingPoint
    op: OperatingPoint
    layout: Layout
    spec: object
    max_bending_lengths_mm: tuple = ()


class ThumbDesign(NamedTuple):
    """Plain bending actuator: length_mm, bend_deg = omega * length, op (OperatingPoint)."""

    length_mm: float
    bend_deg: float
    op: OperatingPoint


class GloveTiming(NamedTuple):
    """Seconds of a glove design, measured by :func:`design_glove` around the calls (the numerical
    results carry none): ``twist_thumb``, the twisting thumb's least squares (glove.json's
    ``thumb_twist.optimiser.wall_s``; None without a twisting thumb)."""

    twist_thumb: float | None = None


class GloveDesign(NamedTuple):
    """spec (GloveSpec); fingers (FingerDesign, ...); thumb (ThumbDesign or None); shared_width_mm (None
    when widths are per finger); max_bend: (omega_max deg/mm, W mm, P kPa), the true maximum over the
    range; curve: the sampled omega_max(W) (:class:`CurveSample`, ...); kink_mm: where m P_crit = P_limit;
    bending_length_rule ("fixed" | "source"); max_bending_length_mm: the glove-wide largest bending segment
    (the file's for "fixed", ceil(largest angle / omega) for "source"); joint_max_lengths_mm: {joint name:
    mm} the source rule's per-joint maxima ({} for "fixed"); twist_thumb: the twisting thumb
    (:class:`softjax.glove.thumb.TwistThumbDesign`) when the file gives thumb twist targets, else None;
    timing: the run's :class:`GloveTiming` (seconds measured by :func:`design_glove`)."""

    spec: object
    fingers: tuple
    thumb: object
    shared_width_mm: float | None
    max_bend: tuple
    curve: tuple = ()
    kink_mm: float | None = None
    bending_length_rule: str = "fixed"
    max_bending_length_mm: float | None = None
    joint_max_lengths_mm: dict = {}
    twist_thumb: object = None
    timing: GloveTiming = GloveTiming()


def designer_for(spec) -> TextileDesigner:
    """A :class:`TextileDesigner` for a :class:`softjax.glove.file.GloveSpec`."""
    base = tx.make_params(width=spec.width_range_mm[0], length=spec.length_mm, thickness=spec.thickness_mm,
                          top=spec.top, bottom=spec.bottom)
    return TextileDesigner(base, spec.pressure_limit_kpa, spec.width_range_mm, spec.balloon_margin,
                           spec.definition, getattr(spec, "width_samples", WIDTH_SAMPLES))


def required_bend(finger, rule="fixed", omega_deg_per_mm=None):
    """(omega_req deg/mm, governing joint name) of a :class:`softjax.glove.file.FingerSpec`.

    Rule "fixed": max_j psi_j / L_max,j (L_max,j the finger's ``max_bending_lengths_mm``). Rule "source":
    the given ``omega_deg_per_mm`` (deg/mm); the governing joint is the one with the largest angle (it sets
    the source's L_max).
    """
    if rule == "source":
        if omega_deg_per_mm is None:
            raise ValueError("bending_length_rule 'source' needs the bend per unit length (deg/mm)")
        return float(omega_deg_per_mm), finger.joint_names[int(np.argmax(finger.joint_angles_deg))]
    ratios = [a / L for a, L in zip(finger.joint_angles_deg, finger.max_bending_lengths_mm)]
    j = int(np.argmax(ratios))
    return ratios[j], finger.joint_names[j]


def source_max_lengths(fingers, omega_deg_per_mm):
    """The source's rule (thesis B.5) for the maximum bending length: the largest required angle over the
    bend per unit length at the pressure limit, rounded up to whole mm.

    Parameters
    ----------
    fingers : sequence of :class:`softjax.glove.file.FingerSpec`
    omega_deg_per_mm : float
        Bend per unit length at the operating (pressure-limit) point, deg/mm.

    Returns
    -------
    (L_max, per_joint)
        L_max = ceil(max over every joint of every finger of psi / omega) (mm) and {joint name:
        ceil(max over the fingers of that joint's angle / omega)} (mm).
    """
    per = {}
    for f in fingers:
        for n, a in zip(f.joint_names, f.joint_angles_deg):
            per[n] = max(per.get(n, 0.0), a)
    # round(.., 9) first: a ratio that is a whole number up to round-off is not rounded up to the next mm
    ceil = lambda a: float(math.ceil(round(a / float(omega_deg_per_mm), 9)))  # noqa: E731
    per = {n: ceil(a) for n, a in per.items()}
    return max(per.values()), per


def design_glove(spec, shared_width: bool | None = None,
                 designer: TextileDesigner | None = None, progress=None) -> GloveDesign:
    """Design every finger (and the thumb) of ``spec``; ``shared_width`` overrides the file's option.

    ``progress``: a callable taking one line (e.g. ``print``) for progress on every wait (compiling the
    textile solves, sampling the width curve, refining its maximum, each finger's width), with the
    elapsed time; None: silent. It changes nothing computed (the same solves in the same order)."""

    d = designer or designer_for(spec)
    t_start = time.perf_counter()
    d.progress = progress
    try:
        if progress is not None:  # the first solves, in the order the search would make them anyway
            with Heartbeat(progress, "compiling the textile solves (first run; cached afterwards): "
                           "ballooning pressure, kink, pressure ramp at the narrowest width",
                           "compiled and solved in {s:.1f} s", short="compiling"):
                d.kink()
                d._lower_state()
            d.samples()
            with Heartbeat(progress, "refining the maximum of omega(W, P_op(W)) (implicit derivatives; "
                           "compiles on the first run)", "maximum refined in {s:.1f} s", short="refining"):
                d.curve()
        return _design_glove(spec, shared_width, d, progress, t_start)
    finally:
        d.progress = None


def _design_glove(spec, shared_width, d, progress, t_start) -> GloveDesign:
    shared = spec.shared_width if shared_width is None else bool(shared_width)
    rule = getattr(spec, "bending_length_rule", "fixed")
    omega_given = getattr(spec, "bend_per_length_deg_per_mm", None)
    own = []
    for f in spec.fingers:
        req, joint = required_bend(f, rule, omega_given)
        j = f.joint_names.index(joint)
        if rule == "source":
            what = f"finger '{f.name}' ({req:g} deg/mm, the file's bend per unit length)"
        else:
            what = (f"finger '{f.name}', joint {joint} ({f.joint_angles_deg[j]:g} deg over at most "
                    f"{f.max_bending_lengths_mm[j]:g} mm)")
        try:
            with Heartbeat(progress, f"finger {f.name}: narrowest width for {req:.4g} deg/mm ({joint})",
                           None, short="solving"):
                own.append((req, joint, d.narrowest_width(req, what)))
            if progress is not None:
                progress(f"  finger {f.name}: width W = {own[-1][2].width_mm:.4f} mm "
                         f"({time.perf_counter() - t_start:.1f} s elapsed)")
        except GloveDesignError as exc:
            exc.finger, exc.joint = f.name, joint
            raise
    W_shared = max(o[2].width_mm for o in own) if shared else None
    if shared:
        governing = max(own, key=lambda o: o[2].width_mm)[2]
        op_shared = d.point(W_shared, governing.dW_domega, governing.dW_dplimit, governing.limited_by,
                            y0=governing.y)
    if rule == "source":  # one bend per unit length at the limit for the whole glove: the widest finger's
        widest = op_shared if shared else max((o[2] for o in own), key=lambda o: o.width_mm)
        omega_src = widest.omega_deg_per_mm
        L_glove, per_joint = source_max_lengths(spec.fingers, omega_src)
    else:
        L_glove, per_joint = spec.max_bending_length_mm, {}
    fingers = []
    for f, (req, joint, op_own) in zip(spec.fingers, own):
        op = op_shared if shared else op_own
        lay = layout(f.link_lengths_mm, f.joint_angles_deg, f.joint_names, op.omega_deg_per_mm,
                     spec.min_straight_length_mm)
        lmax = tuple(per_joint[n] for n in f.joint_names) if rule == "source" else f.max_bending_lengths_mm
        fingers.append(FingerDesign(f.name, req, joint, op_own, op, lay, f, lmax))
    thumb = None
    if spec.thumb_length_mm is not None:
        op = op_shared if shared else d.point(d.w_lo)
        thumb = ThumbDesign(spec.thumb_length_mm, op.omega_deg_per_mm * spec.thumb_length_mm, op)
    twist, twist_s = None, None
    targets = getattr(spec, "thumb_targets", None)
    if targets is not None:
        # on use: only a glove with a twisting thumb needs it
        from softjax.glove.thumb import design_twist_thumb

        op = op_shared if shared else d.point(d.w_lo)
        with Heartbeat(progress, "thumb: wale angles and lengths by least squares (implicit derivatives "
                       "through the textile solves; compiles on the first run)",
                       "thumb designed in {s:.1f} s", short="thumb"):
            t0 = time.perf_counter()
            twist = design_twist_thumb(targets, d.base, op, d.opts)
            twist_s = time.perf_counter() - t0
    return GloveDesign(spec, tuple(fingers), thumb, W_shared, d.max_bend(), d.curve(), d.kink(), rule,
                       L_glove, per_joint, twist, GloveTiming(twist_s))
