"""``softjax crawl FILE --out DIR``: the gait of a worm-like pipe crawler (Connolly 2018 ch. 3).

Reads a pipe-crawler file (four segments: anchor, extender, anchor, rotator, rear to front; its
``[gait]`` table, e.g. designs/pipe_crawler_published.toml), checks every segment's state at its
pressure (ok, below its limit pressure), and turns the source's pressure schedule into the positions
of both ends (:mod:`softjax.crawler.gait`, docs/physics.md section 5.6). With ``--optimise`` (or
``[gait] objective = "gait"``) it first designs the gait from the file's values (largest distance per
cycle with the grip margin, :func:`softjax.crawler.plan.design_gait`) and simulates that design.

Writes, as one complete set: DIR/gait.json (schema ``softjax.crawl/1``), and unless ``--no-plots``
DIR/gait.png (gait diagram) and DIR/crawl.gif (the worm in its pipe). Prints the anchor check, the
forces, the slip threshold and the distance per cycle. Exit 0; 1 the gait design did not converge or
the worm does not advance; 2 bad input or a segment state that is not ok.
"""

from __future__ import annotations

import argparse
import math
import time

from softjax.cli._common import check_input_file, check_out, count, note, save_figures, written

OWNS = ("gait.json", "gait.png", "crawl.gif")


def _nonneg(option, hi):
    def parse(text):
        try:
            v = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{option} must be a number, got {text!r}") from None
        if not (math.isfinite(v) and 0.0 <= v <= hi):
            raise argparse.ArgumentTypeError(f"{option} must lie in [0, {hi:g}], got {text}")
        return v

    return parse


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("file", help="pipe-crawler file (TOML), e.g. designs/pipe_crawler_published.toml")
    parser.add_argument("--out", required=True, help="output folder for gait.json, gait.png, crawl.gif")
    parser.add_argument("--cycles", type=count("--cycles"), default=None,
                        help="cycles drawn and animated (default: the file's [gait] cycles, else 3)")
    parser.add_argument("--pipe-length-mm", type=_nonneg("--pipe-length-mm", 1e5), default=None,
                        help="pipe length to traverse, mm (default: the file's [gait] pipe_length_mm)")
    parser.add_argument("--friction", type=_nonneg("--friction", 10.0), default=None,
                        help="anchor-wall friction coefficient (default: the file's [gait] friction)")
    parser.add_argument("--load-n", type=_nonneg("--load-n", 1e6), default=None,
                        help="resistance of the front end, N (default: the file's [gait] load_n)")
    parser.add_argument("--optimise", action="store_true",
                        help="design the gait first (fibre angles, pressures) from the file's values")
    parser.add_argument("--max-iter", type=count("--max-iter"), default=100,
                        help="iteration limit of the gait design (default 100)")
    parser.add_argument("--no-plots", action="store_true", help="write gait.json only")
    parser.add_argument("--quiet", action="store_true", help="no progress lines")


def run(args) -> int:
    t0 = time.perf_counter()
    args.out = check_out(args.out, OWNS)
    check_input_file(args.file, "pipe-crawler file")
    # imported here, after the paths are checked: a bad path fails before JAX loads (start-up time)
    import dataclasses

    import jax
    import numpy as np

    from softjax import __version__, crawler
    from softjax.core.optim import Heartbeat
    from softjax.crawler import plan
    from softjax.io.jsonio import write_json
    from softjax.io.outputs import OutputSet
    from softjax.plots import animation as anim
    from softjax.plots import use_agg
    from softjax.reports import crawler as report

    use_agg()
    say = None if args.quiet else (lambda s: note(s))
    c = crawler.load(args.file)
    setup, alpha, P, gait = plan.setup_of(c, friction=args.friction)
    over = {k: v for k, v in (("cycles", args.cycles), ("pipe_length_mm", args.pipe_length_mm),
                              ("load_n", args.load_n)) if v is not None}
    gait = dataclasses.replace(gait, **over)
    c = dataclasses.replace(c, gait=gait)
    print(f"softjax crawl: {c.name} ({args.file}), pipe {c.pipe_diameter_mm:g} mm, "
          f"friction {gait.friction:g}, "
          f"front load {gait.load_n:g} N", flush=True)
    with Heartbeat(say, "the source's anchor tube, free at 100 kPa", "done in {s:.1f} s", short="solving"):
        pub = plan.published_anchor()
    print(f"anchor check: 8 mm OD, 1 mm wall, +-70 deg, Elastosil M4601 at 100 kPa, free: outer diameter "
          f"{pub.outer_diameter_mm:.3f} mm (source 14.5 mm, difference {pub.difference_mm:+.3f} mm, "
          f"{pub.difference_percent:+.1f} %)")
    with Heartbeat(say, "segment states, anchors on the wall, one gait cycle (compiling on a first run)",
                   "done in {s:.1f} s", short="solving"):
        info = plan.evaluate(c, alpha, P, setup, gait)
    file_info, optimised = info, None
    status = 0
    if args.optimise or gait.objective == "gait":
        with Heartbeat(say, "gait design (Levenberg-Marquardt from the file's values)", "done in {s:.1f} s",
                       short="optimising"):
            a2, P2, res, _ = plan.design_gait(c, setup, gait, max_iter=args.max_iter,
                                              verbose=None if args.quiet else print)
        b = int(res.best)
        info2 = plan.evaluate(c, a2, P2, setup, gait)
        optimised = (info2, res)
        print(f"gait design: distance per cycle {info.distance_per_cycle_mm:.3f} -> "
              f"{info2.distance_per_cycle_mm:.3f} mm, grip margin {info2.grip_margin:.3f} "
              f"(required >= {gait.min_grip_margin:g}); {res.message[b]}")
        alpha, P, info = a2, P2, info2
        status = 0 if str(res.status[b]) == "converged" else 1
    out = report.build_gait(c, args.file, __version__, pub, file_info, optimised)
    mech = jax.tree_util.tree_map(np.asarray, plan.mechanics_program()(alpha, P, setup))
    pk = [s.pressure_kpa for s in info.segments]
    figs, tl = [], None
    if not args.no_plots:
        tl = crawler.timeline(mech, setup, pk, gait.load_n, gait.cycles, sub=4)
        figs.append(("gait.png", anim.gait_figure(tl, info, f"{c.name}: gait over {gait.cycles} cycles")))
    with OutputSet(args.out) as tmp:
        written(write_json(out, tmp / "gait.json"))
        if figs:
            save_figures(figs, tmp, anim.DPI)
            with Heartbeat(say, "animation (crawl.gif)", "written in {s:.1f} s", short="drawing"):
                anim.write_animation(tl, mech, setup, tmp / "crawl.gif", pk)
            written(tmp / "crawl.gif")
    for a in info.anchors:
        print(f"{a.name}: touches the {c.pipe_diameter_mm:g} mm pipe at "
              f"{a.touch_pressure_kpa:.2f} kPa, "
              f"wall pressure {a.wall_pressure_kpa:.2f} kPa, holding force {a.holding_force_n:.3f} N, "
              f"length change {a.length_change_mm:+.3f} mm" if a.touches_wall else
              f"{a.name}: does NOT reach the wall (no grip)")
    e = info.extender
    print(f"extender: free stroke {e.free_stroke_mm:.3f} mm, blocked force {e.blocked_force_n:.3f} N; "
          + (f"the rear anchor slips against a blocked front below friction {info.slip_friction:.3f}"
             if info.slip_friction else "the rear anchor does not press on the wall: no grip"))
    d, n = info.distance_per_cycle_mm, info.cycles_for_pipe
    print(f"RESULT: distance per cycle {d:.3f} mm, grip margin {info.grip_margin:.3f}; "
          + (f"{n} cycles for the {gait.pipe_length_mm:g} mm pipe" if n is not None
             else "the worm does not advance")
          + f"; final prong twist {info.final_prong_twist_deg:.1f} deg")
    print(f"wrote {args.out / 'gait.json'}" + ("" if args.no_plots else ", gait.png, crawl.gif")
          + f" ({time.perf_counter() - t0:.1f} s in all)")
    return status if n is not None or d > 0 else 1
