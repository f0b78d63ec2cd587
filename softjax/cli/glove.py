"""``softjax glove FILE --out DIR``: design the textile actuators of a glove (docs/physics.md section 6).

Writes DIR/glove.json (per finger: width, operating pressure, bend per unit length, every segment with
type and length, dropped segments, maximum bending length per joint; the sampled curve omega(W, P_op(W));
with thumb twist targets the twisting thumb's wale angles, lengths and its errors beside the plain
thumb's; schema ``softjax.glove-result/1``, see :mod:`softjax.glove.file` and docs/files.md),
DIR/<finger>.png per finger, DIR/thumb.png (the plain bending thumb's arc; with thumb twist targets the
twisting thumb's 3-D chain against its target chain and the plain thumb, side view and view along the base
axis: :func:`thumb_figure`), DIR/width_curve.png (omega(W, P_op(W)) with the requirements, the chosen
width, the maximum and the kink) and DIR/overview.png (flat pattern, and side views over the targets).
``--requirements NAME`` (alias ``--targets``, as for the elastomer design files) selects a
``[requirement_sets.NAME]`` table of the glove file. Progress on every wait (compiling, sampling the width
curve with the time left, refining its maximum, each finger, drawing, writing) with elapsed times;
``--quiet`` silences it. The last line printed (also with ``--quiet``), ``RESULT: ...``, gives the
width(s) (mm), the operating pressure(s) (kPa), each finger's bend per unit length against its requirement
(deg/mm), the thumb's bend (deg) or the twisting thumb's max twist and bend errors (deg, the plain thumb's
beside them) and whether every requirement is met (:func:`unmet`). Exit 0 when every requirement is met, 1
when one is missed (the files are still written), 2 for a glove file that cannot be designed at all (a
requirement no width reaches).

``--out`` and the glove file are checked before any work; DIR is written as one complete set
(:class:`softjax.io.outputs.OutputSet`): an interrupted or failed run leaves the previous set, or
nothing new (never an empty folder).
"""

from __future__ import annotations

import argparse
import time

from softjax.cli._common import check_input_file, check_out, note, save_figures, written

#: dots per inch of the PNGs
DPI = 130


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("file", help="glove design file (TOML), e.g. designs/glove.toml")
    parser.add_argument("--out", required=True, help="output folder for glove.json and the PNGs")
    g = parser.add_mutually_exclusive_group()
    g.add_argument("--shared-width", dest="shared", action="store_true", default=None,
                   help="one width for all fingers (the widest finger's), overriding the file")
    g.add_argument("--per-finger-width", dest="shared", action="store_false",
                   help="each finger its own narrowest width, overriding the file")
    parser.add_argument("--requirements", "--targets", dest="requirements", default="default",
                        help="requirement set: 'default' ([requirements]) or a name under [requirement_sets] "
                             "(e.g. source)")
    parser.add_argument("--no-plots", action="store_true", help="write glove.json only")
    parser.add_argument("--quiet", action="store_true",
                        help="no progress lines (compiling, sampling, refining, drawing, writing); the "
                             "summary is still printed")


def run(args) -> int:
    """Design the glove and write DIR (parsed ``args`` from :func:`add_arguments`); returns 0."""
    out = check_out(args.out, ("glove.json", "*.png"))
    check_input_file(args.file, "glove file")
    # on use: `softjax --help` imports every command module (start-up time)
    from softjax import glove
    from softjax.core.optim import Heartbeat
    from softjax.glove import file as glove_file
    from softjax.io import jsonio as _io
    from softjax.io.outputs import OutputSet
    from softjax.reports import glove as glove_report

    t0 = time.perf_counter()
    spec = glove_file.load(args.file, requirements=args.requirements)
    note(f"softjax glove: {spec.name} ({len(spec.fingers)} fingers, {spec.definition} pressure, "
         f"limit {spec.pressure_limit_kpa:g} kPa, width {spec.width_range_mm[0]:g}-"
         f"{spec.width_range_mm[1]:g} mm, requirements '{spec.requirement_set}', bending-length rule "
         f"'{spec.bending_length_rule}', margin {spec.balloon_margin:g})")
    say = None if getattr(args, "quiet", False) else note
    design = glove.design_glove(spec, shared_width=args.shared, progress=say)
    om_max, W_max, P_max = design.max_bend
    note(f"  omega(W, P_op) peaks at {om_max:.4f} deg/mm (W {W_max:.4f} mm, {P_max:.1f} kPa); kink "
         f"{design.kink_mm:.4f} mm; {sum(s.ok for s in design.curve)}/{len(design.curve)} sampled widths ok")
    if design.bending_length_rule == "source":
        note(f"  source rule: max bending length {design.max_bending_length_mm:g} mm (per joint "
             + ", ".join(f"{k} {v:g}" for k, v in design.joint_max_lengths_mm.items()) + " mm)")
    for f in design.fingers:
        segs = ", ".join(f"{s.name} {s.length_mm:.2f}" for s in f.layout.segments)
        drop = "; dropped " + ", ".join(f"{d.name} ({d.length_mm:.2f})" for d in f.layout.dropped) \
            if f.layout.dropped else ""
        note(f"  {f.name:8s} W {f.op.width_mm:.4f} mm (own {f.own.width_mm:.4f}), "
             f"P {f.op.pressure_kpa:.1f} kPa, w {f.op.omega_deg_per_mm:.4f} deg/mm "
             f"[need {f.required_omega_deg_per_mm:.4f}, {f.governing_joint}]"
             f": {segs} mm{drop}; tip error {f.layout.tip_error_mm:.1e} mm")
    if design.thumb is not None:
        t = design.thumb
        note(f"  thumb    {t.length_mm:g} mm bending, {t.bend_deg:.1f} deg at {t.op.pressure_kpa:.1f} kPa")
    if design.twist_thumb is not None:
        tt = design.twist_thumb
        segs = ", ".join(f"{n} {L:.2f} mm wale {w:+.1f} deg" for n, L, w in
                         zip(tt.targets.joint_names, tt.twisting.lengths_mm, tt.twisting.wale_deg))
        note(f"  thumb (twisting, {tt.status}): {segs}")
        for what, e in (("twisting", tt.twisting.errors), ("plain", tt.plain.errors)):
            note(f"    {what:8s} max errors: link {e.link_mm:.2f} mm, bend {e.bend_deg:.2f} deg, "
                 f"twist {e.twist_deg:.2f} deg")
    result = glove_report.build(design)
    figs = []
    if not args.no_plots:
        # on use: `softjax --help` imports every command module (start-up time)
        from softjax.plots import glove as glove_plot
        from softjax.plots import use_agg

        use_agg()
        with Heartbeat(say, "drawing the figures", "figures drawn in {s:.1f} s", short="drawing"):
            figs = [(f"{f.name}.png", glove_plot.plot_finger(f)) for f in design.fingers]
            figs += thumb_figure(design)
            figs.append(("width_curve.png", glove_plot.plot_width_curve(design)))
            figs.append(("overview.png", glove_plot.plot_overview(design)))
    with Heartbeat(say, f"writing {1 + len(figs)} file(s) to {out}", None, short="writing"), \
            OutputSet(out) as tmp:
        names = [written(_io.write_json(result, tmp / "glove.json")).name]
        names += [p.name for p in save_figures(figs, tmp, DPI)]
    note(f"wrote {', '.join(names)} to {out} ({time.perf_counter() - t0:.1f} s)")
    note(_result(design))
    return exit_code(design)


def thumb_figure(design) -> list:
    """``[("thumb.png", figure)]`` of a designed glove: with a twisting thumb its configurations figure
    (:func:`softjax.plots.glove.plot_twist_thumb`: the twisting thumb's 3-D chain against its target chain
    and the plain bending thumb, side view and view along the base axis), else the plain bending thumb's
    arc (:func:`softjax.plots.glove.plot_thumb`); ``[]`` without a thumb."""
    # on use: `softjax --help` imports every command module (start-up time)
    from softjax.plots import glove as glove_plot

    if getattr(design, "twist_thumb", None) is not None:
        return [("thumb.png", glove_plot.plot_twist_thumb(design.twist_thumb))]
    if design.thumb is not None:
        return [("thumb.png", glove_plot.plot_thumb(design.thumb))]
    return []


def exit_code(design) -> int:
    """0 when every requirement is met, 1 when the glove was designed and written but misses one (the
    ``RESULT:`` line lists which), as ``softjax design`` exits 1 for a design that did not converge."""
    return 1 if unmet(design) else 0


def unmet(design) -> list[str]:
    """The requirements a designed glove misses, one phrase each (empty: every requirement met): per
    finger, a bend per unit length below its requirement, an operating pressure above the limit, a width
    outside the range, or an operating state that is not stable and converged."""
    spec = design.spec
    lo, hi = spec.width_range_mm
    bad = []
    for f in design.fingers:
        op, need = f.op, f.required_omega_deg_per_mm
        if not op.omega_deg_per_mm >= need * (1.0 - 1e-6):
            bad.append(f"{f.name} bends {op.omega_deg_per_mm:.3f} < {need:.3f} deg/mm")
        if not op.pressure_kpa <= spec.pressure_limit_kpa * (1.0 + 1e-9):
            bad.append(f"{f.name} needs {op.pressure_kpa:.1f} > {spec.pressure_limit_kpa:g} kPa")
        if not lo - 1e-9 <= op.width_mm <= hi + 1e-9:
            bad.append(f"{f.name} width {op.width_mm:.3f} mm outside {lo:g}-{hi:g} mm")
        if not (op.stable and op.converged):
            bad.append(f"{f.name} state not stable and converged")
    return bad


def _result(design) -> str:
    """The one ``RESULT:`` line: the width(s) (mm) and operating pressure(s) (kPa), each finger's bend per
    unit length against its requirement (deg/mm), the thumb's bend (deg) or, with a twisting thumb, its max
    twist and bend errors (deg) beside the plain thumb's (and the link errors, mm, where either is >= 0.05
    mm), and whether every requirement is met."""
    fs = design.fingers
    if design.shared_width_mm is not None:
        width = f"shared width {design.shared_width_mm:.3f} mm"
    else:
        width = "widths " + ", ".join(f"{f.name} {f.op.width_mm:.3f}" for f in fs) + " mm"
    ps = [f"{f.op.pressure_kpa:.1f}" for f in fs]
    at = f"at {ps[0]} kPa" if len(set(ps)) == 1 else "at " + ", ".join(
        f"{f.name} {p}" for f, p in zip(fs, ps)) + " kPa"
    bends = ", ".join(f"{f.name} {f.op.omega_deg_per_mm:.3f}/{f.required_omega_deg_per_mm:.3f}" for f in fs)
    thumb = "" if design.thumb is None else f"; thumb {design.thumb.bend_deg:.1f} deg"
    if design.twist_thumb is not None:  # the twisting thumb replaces the plain thumb's bend in the line
        a, b = design.twist_thumb.twisting.errors, design.twist_thumb.plain.errors
        link = f", link {a.link_mm:.1f}/{b.link_mm:.1f} mm" if max(a.link_mm, b.link_mm) >= 0.05 else ""
        thumb = (f"; thumb err twist/bend {a.twist_deg:.1f}/{a.bend_deg:.1f} deg (plain {b.twist_deg:.1f}/"
                 f"{b.bend_deg:.1f}){link}")
    bad = unmet(design)
    verdict = "every requirement met" if not bad else "REQUIREMENTS NOT MET: " + "; ".join(bad)
    return f"RESULT: {width} {at}; bend/needed {bends} deg/mm{thumb}; {verdict}"
