"""``softjax design FILE --out DIR``: design a multi-segment elastomer actuator from a TOML design file.

The file's ``kind`` key selects the job: ``"actuator"`` (default; designs/index_finger.toml) writes
DIR/recipe.json (schema ``softjax.recipe/1``, softjax/reports/recipe.py: the exact and the
fabrication-rounded recipe, the rounded one re-evaluated by the forward model), the fabrication drawing
DIR/fabrication.png and DIR/fabrication.svg (softjax/plots/drawing.py) and DIR/configurations_3d.png,
DIR/configurations_2d.png, DIR/errors.png (softjax/plots/recipe.py; ``--whole-fibres``:
design with whole fibre counts; ``--tolerance``: recipe.json gains ``tolerance`` and the configuration
figures the fabrication bands; ``--robust``: the robust design, with ``tolerance`` and
``robust_comparison``, docs/physics.md section 5.8); ``"pipe_crawler"`` (designs/pipe_crawler.toml)
designs every crawler segment on its own and writes DIR/recipe.json (schema ``softjax.pipe_crawler/1``,
softjax/reports/crawler.py) and DIR/crawler.png (figure.py). Prints progress on every wait (compiling
the design program, the optimiser's log with a legend of its columns, a line when something changes or
every 5 s, evaluating the rounded recipe, drawing, writing; each with the elapsed time); ``--quiet``
silences it. A pipe crawler whose segments miss a requirement is reported (segment, needed, achieved),
written with ``requirements_met = false``, and the command exits with status 1.

``--search-layouts [--max-segments N]`` (actuator files): the file's segments are replaced by the layout
and materials a search chooses (softjax/actuator/layout/search.py: grammar, exact lower bounds, batched
screening and multi-start design, ranking, Pareto front; budget N segments, default 8). DIR also gets
DIR/layouts.csv and DIR/layouts.json (the ranked table, softjax/reports/layout.py) and
DIR/pareto.png; recipe.json and the figures are those of the chosen layout, designed again by the file's
optimiser. A chosen layout whose search-stage optimisation did not converge is reported.

The last line answers the designer's question: are the targets met to the precision that matters
(``[objective] tolerance_link_mm`` / ``tolerance_bend_deg``, default the fabrication rounding;
recipe.json's ``verdict``, :mod:`softjax.actuator.verdict`), with the optimiser's own outcome beside it
(``RESULT: targets met (every error within 0.5 mm / 1 deg; largest: link 0.004 mm, bend 0.004 deg;
rounded recipe: ...); optimiser: converged (relative change 6e-11 < 1e-10) after 70 iterations, objective
1.406e-04``, or ``RESULT: targets NOT met (link 3.845 mm > 0.5 mm; ...); optimiser: NOT CONVERGED
(iteration limit 100 reached; ...)``; per segment for a crawler). Exit status: 0 targets met (even when
the optimiser stopped at its iteration limit; for a crawler, every segment converged and every
requirement met); 1 targets not met -- the outputs are still written; 2 bad input (e.g. objective
weights that are all zero).

The options and paths are checked before any work (``--out`` an existing file or an unwritable place,
the design file missing, a folder or not UTF-8, a count that is not a positive integer: exit 2). DIR is
written as one complete set (:class:`softjax.io.outputs.OutputSet`): an interrupted or failed run
leaves the previous set, or nothing new.
"""

from __future__ import annotations

import argparse
import sys
import time

from softjax.cli._common import check_input_file, check_out, count, save_figures, written

#: the files this command writes into --out (an existing --out may hold only these)
OWNS = ("recipe.json", "configurations_3d.png", "configurations_2d.png", "errors.png", "crawler.png",
        "fabrication.png", "fabrication.svg", "layouts.csv", "layouts.json", "pareto.png")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("file", help="design file (TOML), e.g. designs/index_finger.toml")
    parser.add_argument("--out", required=True, help="output folder for recipe.json and the PNGs")
    parser.add_argument(
        "--targets",
        default="default",
        help="target set: 'default' ([targets]) or a name under [target_sets] (e.g. grasp)",
    )
    parser.add_argument(
        "--follow",
        choices=("top", "bottom"),
        default=None,
        help="line that follows the motion (overrides the file; bottom = glove-mounted)",
    )
    parser.add_argument(
        "--objective",
        choices=("links", "source"),
        default=None,
        help="objective (overrides the file): weighted link/angle errors, or the source's 4.13",
    )
    parser.add_argument("--method", choices=("lm", "lbfgsb"), default=None,
                        help="optimiser (overrides the file): lm (Levenberg-Marquardt) or lbfgsb")
    from softjax.actuator.designfile import OPTIMISER  # the design file's ranges of the same keys

    st, it = OPTIMISER["starts"], OPTIMISER["max_iter"]
    parser.add_argument(
        "--starts", type=count("--starts", int(st.lo), st.hi, st.hi_inc), default=None,
        help=f"number of starts, {int(st.lo)} to {int(st.hi)} as in the design file (overrides the file; "
             "the source's guess first)",
    )
    parser.add_argument("--max-iter", type=count("--max-iter", int(it.lo), it.hi, it.hi_inc), default=None,
                        help=f"iteration limit, {int(it.lo)} to {int(it.hi)} as in the design file "
                             "(overrides the file)")
    parser.add_argument(
        "--whole-fibres", action="store_true", default=None,
        help="design with whole fibre counts round(fibre_density sin|alpha|) (overrides the file's "
             "[materials] whole_fibres)",
    )
    parser.add_argument(
        "--tolerance", action="store_true",
        help="also analyse the design's fabrication tolerances (the file's [tolerances], else the "
             "defaults): recipe.json gains 'tolerance' (1 sigma per configuration, linearised and Monte "
             "Carlo, feasible fraction, sensitivity table) and the configuration figures show the bands",
    )
    parser.add_argument(
        "--robust", action="store_true",
        help="after the nominal design, minimise the expected squared error over the tolerances "
             "([tolerances] robust_mode: linearised, samples, or stochastic = Adam on fresh samples, "
             "robust_steps steps); the recipe is the robust design's, with 'tolerance' and "
             "'robust_comparison' (nominal against robust under the same samples); implies --tolerance",
    )
    parser.add_argument(
        "--search-layouts", action="store_true",
        help="choose the segment layout and materials automatically (actuator files): writes layouts.csv, "
             "layouts.json (ranked table), pareto.png and the chosen layout's recipe",
    )
    parser.add_argument("--max-segments", type=count("--max-segments"), default=None,
                        help="with --search-layouts: budget on the total number of segments (default 8)")
    parser.add_argument("--no-plots", action="store_true",
                        help="write recipe.json only (no PNG, no fabrication drawing)")
    parser.add_argument("--quiet", action="store_true",
                        help="no progress lines (compiling, the optimiser's log, evaluating, drawing, "
                             "writing); the summary and the RESULT line are still printed")


def run(args) -> int:
    # on use: `softjax --help` imports every command module (start-up time)
    from softjax.actuator.designfile import read_toml
    from softjax.core.errors import DesignFileError
    from softjax.plots import use_agg

    args.out = check_out(args.out, OWNS)
    check_input_file(args.file, "design file")
    use_agg()

    kind = read_toml(args.file).get("kind", "actuator")
    searching = getattr(args, "search_layouts", False)
    if getattr(args, "max_segments", None) is not None and not searching:
        raise DesignFileError("--max-segments applies with --search-layouts only")
    if searching and kind != "actuator":
        raise DesignFileError(f"{args.file}: --search-layouts applies to actuator files; this file has "
                              f"kind = {kind!r}")
    if kind == "pipe_crawler":
        return run_crawler(args)
    if kind != "actuator":
        raise DesignFileError(f"{args.file}: key 'kind' = {kind!r}; allowed: actuator, pipe_crawler")
    return run_layout_search(args) if searching else run_actuator(args)


def run_crawler(args) -> int:
    """The pipe-crawler job (see module docstring)."""
    t0 = time.perf_counter()
    # imported on use: the actuator jobs do not load the crawler (start-up time)
    from softjax import __version__, crawler
    from softjax.io.outputs import OutputSet
    from softjax.plots import crawler as figure
    from softjax.reports import crawler as report

    c = crawler.load(args.file)
    other = [
        f"--{k.replace('_', '-')}"
        for k in ("follow", "objective", "method")
        if getattr(args, k, None) is not None
    ] + (["--targets"] if args.targets != "default" else [])
    if other:
        print(f"softjax design: {', '.join(other)} apply to actuator files; ignored for a pipe crawler")
    say = None if args.quiet else print
    print(f"softjax design: {c.name} ({args.file}), pipe crawler, {len(c.segments)} segments")
    if c.gait is not None and c.gait.objective == "gait":
        print(f"softjax design: {args.file}: gait.objective = 'gait' is designed by `softjax crawl`; "
              f"here every segment is designed on its own")
    res, seconds = [], []  # every segment designed on its own, timed here (recipe.json's solver.wall_s)
    for seg in c.segments:
        t_seg = time.perf_counter()
        res.append(crawler.design_segment(c, seg, max_iter=args.max_iter, starts=args.starts, verbose=say))
        seconds.append(time.perf_counter() - t_seg)
    rec = report.build(c, res, __version__, time.perf_counter() - t0, seconds)
    figs = [] if args.no_plots else [("crawler.png", figure.figure(c, res))]
    with OutputSet(args.out) as tmp:
        written(report.write_json(rec, tmp))
        pngs = save_figures(figs, tmp, figure.DPI)
    path = args.out / "recipe.json"
    print(
        f"{'segment':13s} {'role':9s} {'P kPa':>6s} {'limit kPa':>10s} {'alpha deg':>9s} "
        f"{'wall mm':>7s}  result"
    )
    for r in res:
        lim = (
            f"{r.limit_pressure_kpa:.1f}"
            if r.limit_pressure_kpa
            else f">{r.limit_searched_to_kpa:.0f}"
        )
        if r.role == "anchor":
            txt = (
                f"touches the {0.5 * c.pipe_diameter_mm:g} mm wall at {r.touch_pressure_kpa:.2f} kPa "
                f"(contact {r.contact_pressure_kpa:.2f} kPa), length change "
                f"{r.extension_at_touch_mm:.3f} mm"
                if r.touches_wall
                else f"does not reach the wall (ro {r.ro_mm:.3f} mm)"
            )
        elif r.role == "extender":
            txt = f"stroke {r.stroke_mm:.3f} mm, wall gap {r.wall_gap_mm:.3f} mm"
        else:
            txt = f"prong rotation {r.prong_rotation_deg:.6f} deg, extension {r.extension_mm:.3f} mm"
        print(
            f"{r.name:13s} {r.role:9s} {r.pressure_kpa:6.1f} {lim:>10s} {r.alpha_deg:9.3f} "
            f"{r.wall_mm:7.3f}  {txt}" + ("" if r.converged else "  (optimiser not converged)")
        )
    print(
        f"wrote {path}" + "".join(f", {p.name}" for p in pngs) + f" ({time.perf_counter() - t0:.1f} s in all)"
    )
    fails = [f for r in res for f in r.failures]
    if fails:
        print("DESIGN FAILS ITS REQUIREMENTS (recipe.json has requirements_met = false):", file=sys.stderr)
        for f in fails:
            print(f"  {f}", file=sys.stderr)
    bad = [r for r in res if r.status != "converged"]
    for r in res:
        print(f"RESULT: segment {r.name} ({r.role}): {r.solver.message}")
    print(
        f"RESULT: {'converged' if not bad else 'NOT CONVERGED'} ({len(res) - len(bad)} of {len(res)} "
        "segments converged" + ("" if not fails else f"; {len(fails)} requirement(s) "
                                "failed") + ")"
    )
    return 1 if bad or fails else 0


def _say(line: str) -> None:
    """A progress line, flushed at once (the CLI's ``verbose``)."""
    print(line, flush=True)


def _load_actuator(args):
    # on use: `softjax --help` imports every command module (start-up time)
    from softjax.actuator import designfile

    df = designfile.load(args.file)
    if getattr(args, "whole_fibres", None):
        df = df.with_whole_fibres(True)
    return df


def run_actuator(args) -> int:
    return _actuator_job(args, _load_actuator(args), time.perf_counter())


def run_layout_search(args) -> int:
    """The layout search, then the chosen layout's actuator job (see module docstring)."""
    t0 = time.perf_counter()
    # on use: `softjax --help` imports every command module (start-up time)
    from softjax import __version__
    from softjax.actuator.layout.search import layout_design_file, search
    from softjax.actuator.segments import ElastomerModels
    from softjax.core.errors import DesignFileError
    from softjax.core.optim import Heartbeat
    from softjax.plots import layout as layout_plot
    from softjax.reports import layout as layout_report

    df = _load_actuator(args)
    if (args.objective or df.objective) != "links":
        raise DesignFileError(f"{args.file}: --search-layouts ranks layouts by the 'links' objective; "
                              f"objective = {(args.objective or df.objective)!r} (use --objective links)")
    if args.targets not in df.targets:
        raise DesignFileError(f"{args.file}: no target set {args.targets!r}; available: "
                              f"{', '.join(df.targets)}")
    if args.follow is not None:
        # on use: `softjax --help` imports every command module (start-up time)
        import dataclasses

        df = dataclasses.replace(df, actuator=df.actuator.with_follow(args.follow))
    say = None if args.quiet else _say
    n_max = 8 if args.max_segments is None else args.max_segments
    print(f"softjax design --search-layouts: {df.name} ({args.file}), targets '{args.targets}', at most "
          f"{n_max} segments", flush=True)
    with Heartbeat(say, "searching layouts", "layout search done in {s:.1f} s", short="searching"):
        res = search(df, ElastomerModels(df.actuator.materials), args.targets, n_max, seed=df.seed,
                     verbose=say)
    top = res.best
    table = layout_report.rows(res)
    print(f"{'rank':>4s}  {'layout':44s} {'stage':9s} {'objective':>10s} {'rms':>7s} {'cost':>4s} "
          "pareto  status")
    for r in table[:10]:
        if r["rank"] is None:
            break
        print(f"{r['rank']:4d}  {r['layout']:44s} {r['stage']:9s} {r['objective']:10.4g} "
              f"{r['rms_error']:7.4f} {r['fabrication_cost']:4d} {'yes' if r['pareto'] else '':6s}  "
              f"{r['status']}")
    n_pruned = sum(1 for r in table if r["stage"] == "pruned")
    print(f"{len(table)} candidates ({res.n_structures} structures): {len(table) - n_pruned} fitted, "
          f"{n_pruned} pruned by their lower bounds; chosen: {top.layout.code()}", flush=True)
    if top.status != "converged":
        print(f"NOTE: the chosen layout's search-stage optimisation did not converge ({top.message}); "
              "its recipe below is designed again by the file's optimiser", flush=True)
    rec = layout_report.build(res, args.file, args.targets, __version__)

    def extra(tmp):
        out = [written(layout_report.write_csv(table, tmp / "layouts.csv")),
               written(layout_report.write_json(rec, tmp / "layouts.json"))]
        if not args.no_plots:
            out += save_figures([("pareto.png", layout_plot.figure(res, f"{df.name}: layout search"))], tmp,
                                layout_plot.DPI)
        return out

    return _actuator_job(args, layout_design_file(df, top), t0, extra)


def _actuator_job(args, df, t0, extra=None) -> int:
    """Design ``df`` and write its output set (``extra(tmp)`` writes further files into it)."""
    # on use: `softjax --help` imports every command module (start-up time)
    from softjax import __version__
    from softjax.actuator.fabrication import rounded_check
    from softjax.actuator.run import design_timed, evaluate_rounded
    from softjax.actuator.segments import ElastomerModels
    from softjax.actuator.targets import max_errors
    from softjax.actuator.verdict import design_verdict, result_line
    from softjax.core.optim import Heartbeat
    from softjax.io.jsonio import write_json
    from softjax.io.outputs import OutputSet
    from softjax.plots import drawing
    from softjax.plots import recipe as recipe_figures
    from softjax.reports import recipe as recipe_report

    models = ElastomerModels(df.actuator.materials)
    say = None if args.quiet else _say
    print(
        f"softjax design: {df.name} ({args.file}), targets '{args.targets}', follow "
        f"{args.follow or df.actuator.follow}", flush=True
    )
    pb, ev, sim, res, timing = design_timed(  # the optimiser's seconds measured there, around its call
        df,
        models,
        args.targets,
        args.follow,
        args.objective,
        args.method,
        args.starts,
        args.max_iter,
        verbose=say,
    )
    tol_block = comparison = bands = None
    if getattr(args, "robust", False) or getattr(args, "tolerance", False):
        # on use: `softjax --help` imports every command module (start-up time)
        from softjax.actuator import tolerance
        from softjax.actuator.run import robust_timed, tolerance_of
        from softjax.plots import tolerance as tolerance_plot
        from softjax.reports import tolerance as tolerance_report

        tol = df.tolerances or tolerance.Tolerances()
        if getattr(args, "robust", False):
            ev_nom, nominal_s = ev, timing.optimisation
            details = None
            if df.robust_mode == "stochastic":  # Adam on fresh samples: robust_steps, not --max-iter
                # on use: `softjax --help` imports every command module (start-up time)
                from softjax.actuator.run import Timing, simulation_of
                from softjax.actuator.tolerance import stochastic

                if say is not None:
                    say("robust design (stochastic) from the nominal optimum")
                st, st_timing = stochastic.timed_design(pb, res.u[res.best], tol, verbose=say)
                rp, ev, res, timing = st.problem, st.evaluation, st.opt, Timing(st_timing.total)
                sim, details = simulation_of(pb, ev), tolerance_report.stochastic_details(st, st_timing)
            else:
                rp, ev, sim, res, timing = robust_timed(pb, res, tol, df.robust_mode, args.max_iter,
                                                        verbose=say)
            comparison = tolerance_report.compare(pb, ev_nom, ev, tol, robust=rp, details=details)
            comparison["cost_s"] = {"nominal_optimisation": float(nominal_s),
                                    "robust_optimisation": float(timing.optimisation)}
            a, b = comparison["nominal"], comparison["robust"]
            print(f"robust ({df.robust_mode}) vs nominal under the same {comparison['samples']} samples: "
                  f"expected squared error {b['expected_sq_error']:.4g} vs {a['expected_sq_error']:.4g}, "
                  f"nominal error {b['nominal_sq_error']:.4g} vs {a['nominal_sq_error']:.4g}, feasible "
                  f"{b['feasible_fraction']:.3f} vs {a['feasible_fraction']:.3f}", flush=True)
        an = tolerance_of(pb, ev, tol, verbose=say)
        tol_block = tolerance_report.report(an)
        if not args.no_plots:
            bands = tolerance_plot.sample_chains(an)
        print(tolerance_report.summary_line(tol_block), flush=True)
    with Heartbeat(say, "evaluating the rounded recipe (whole fibres) at the design pressures",
                   "rounded recipe evaluated in {s:.1f} s", short="evaluating"):
        rounded = evaluate_rounded(pb, ev, df.fabrication)
    total = time.perf_counter() - t0
    rec = recipe_report.build(pb, df, ev, sim, res, args.targets, __version__, total, timing.optimisation,
                              rounded=rounded, tolerance=tol_block, robust_comparison=comparison)
    figs = []
    if not args.no_plots:
        with Heartbeat(say, "drawing the figures", "figures drawn in {s:.1f} s", short="drawing"):
            figs = recipe_figures.figures(pb, sim, title=df.name, bands=bands, rounded=rounded[2])
    n_files = 1 + (0 if args.no_plots else 2 + len(figs)) + (0 if extra is None else 3 - bool(args.no_plots))
    with Heartbeat(say, f"writing {n_files} file(s) to {args.out}", "written in {s:.1f} s",
                   short="writing"), \
            OutputSet(args.out) as tmp:
        written(write_json(rec, tmp / "recipe.json"))
        pngs = [] if args.no_plots else [written(p) for p in drawing.save(rec, tmp)]
        pngs += save_figures(figs, tmp, recipe_figures.DPI)
        if extra is not None:
            pngs += extra(tmp)
    path = args.out / "recipe.json"
    mx = rec["max_abs_error"]
    print(
        f"objective {rec['objective']['value']:.4e} (best of {len(res.value)} starts, start {res.best}); "
        f"max |error|: links {mx['link_mm']:.3f} mm, bends {mx['bend_deg']:.3f} deg"
        + (f", twists {mx['twist_deg']:.3f} deg" if "twist_deg" in mx else "")
    )
    print(f"{'segment':8s} {'type':10s} {'l0 mm':>8s} {'alpha deg':>9s} {'fibres':>6s} {'start mm':>8s}"
          f"   rounded: {'l0':>5s} {'alpha':>5s} {'n':>3s} {'start':>6s}   published")
    for s in rec["segments"]:
        pub, r = s["published"], s["rounded"]
        ptxt = f"{pub['length_mm']:6.2f} mm {pub['alpha_deg']:6.2f} deg" if pub else "-"
        print(
            f"{s['name']:8s} {s['type']:10s} {s['initial_length_mm']:8.2f} "
            f"{s['fibre_angles_deg'][0]:9.2f} {s['fibres_per_family']:6.2f} {s['start_mm']:8.2f}"
            f"            {r['initial_length_mm']:5.1f} {r['fibre_angles_deg'][0]:5.0f} "
            f"{r['fibres_per_family']:3d} {r['start_mm']:6.1f}   {ptxt}"
        )
    print("pressures kPa: " + ", ".join(f"{c['pressure_kpa']:.2f}" for c in rec["configurations"]))
    rr = rec["rounded_recipe"]
    m_e, m_r = rr["max_abs_error"]["exact"], rr["max_abs_error"]["rounded"]

    def _fmt(m):
        return ", ".join(f"{k} {'-' if v is None else f'{v:.3f}'}" for k, v in m.items())

    print(
        f"rounded recipe ({rr['rounding']['length_step_mm']:g} mm, {rr['rounding']['angle_step_deg']:g} deg, "
        f"whole fibres) at the same pressures: max |error| {_fmt(m_r)} (exact recipe: {_fmt(m_e)}); "
        + ("every state ok" if rr["all_states_ok"] else
           "NOT EVERY STATE OK: " + "; ".join(f"{b['pressure_kpa']:.1f} kPa: {', '.join(b['segments'])}"
                                              for b in rr["not_ok"]))
    )
    print(
        f"wrote {path}" + "".join(f", {p.name}" for p in pngs) + f" ({time.perf_counter() - t0:.1f} s in all)"
    )
    # the answer, last and prominent: are the targets met to the precision that matters (recipe.json
    # "verdict"), with the optimiser's own outcome beside it; exit 0 exactly when they are
    v = design_verdict(df, max_errors(pb, sim), rounded_check(pb, sim, rounded))
    print(result_line(v, rec["optimiser"]["message"]), flush=True)
    return 0 if v.targets_met else 1


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="python -m softjax.cli.design")
    add_arguments(parser)
    return run(parser.parse_args(argv))


if __name__ == "__main__":
    sys.exit(main())
