"""``softjax tolerance FILE --out DIR``: how far a fabricated actuator's motion scatters.

Analyses an existing design, no optimisation (docs/physics.md section 5.8): the layout, materials,
targets and ``[tolerances]`` come from the design file FILE (defaults where it has no such table); the
design is ``--recipe recipe.json`` (one written by ``softjax design``: its initial lengths, fibre angles
and configuration pressures) or, without it, the file's published design (``published_alpha_deg`` /
``published_length_mm`` of every segment) at the target set's ``pressures_kpa``.

Writes DIR/tolerance.json (schema ``softjax.tolerance/1``: the block recipe.json's ``tolerance`` holds,
:func:`softjax.reports.tolerance.report`, with the design analysed) and, unless ``--no-plots``,
DIR/tolerance_2d.png and DIR/tolerance_3d.png (the configuration figures with the fabrication bands).
Prints the 1 sigma of every measure per configuration (linearised and Monte Carlo), the feasible
fraction and the largest sensitivities as sentences, then, last (also with ``--quiet``), ``RESULT: ...``:
the largest 1 sigma link (mm) and bend (deg) scatter over the configurations, linearised and Monte
Carlo, and how many Monte Carlo samples were feasible. Exit 0; 2 bad input.
"""

from __future__ import annotations

import argparse
import sys
import time

from softjax.cli._common import check_input_file, check_out, count, save_figures, written

OWNS = ("tolerance.json", "tolerance_2d.png", "tolerance_3d.png")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("file", help="design file (TOML) with the layout and [tolerances]")
    parser.add_argument("--out", required=True, help="output folder for tolerance.json and the PNGs")
    parser.add_argument("--recipe", default=None,
                        help="recipe.json of the design to analyse (default: the file's published design)")
    parser.add_argument("--targets", default="default", help="target set ('default' or a [target_sets] name)")
    from softjax.actuator.designfile import TOLERANCES  # the design file's ranges of the same keys

    n, sd = TOLERANCES["samples"], TOLERANCES["seed"]
    parser.add_argument("--samples", type=count("--samples", int(n.lo), n.hi, n.hi_inc), default=None,
                        help="Monte Carlo samples (overrides [tolerances] samples; "
                        f"{int(n.lo)} to {int(n.hi)}, as in the design file)")
    parser.add_argument("--seed", type=count("--seed", int(sd.lo), sd.hi, sd.hi_inc), default=None,
                        help=f"seed of the samples (an integer in [{int(sd.lo)}, {int(sd.hi)}), as in the "
                        "design file)")
    parser.add_argument("--top", type=count("--top"), default=3,
                        help="contributions kept per measure in the sensitivity table (default 3)")
    parser.add_argument("--no-plots", action="store_true", help="write tolerance.json only")
    parser.add_argument("--quiet", action="store_true", help="no progress lines")


def run(args) -> int:
    t0 = time.perf_counter()
    args.out = check_out(args.out, OWNS)
    check_input_file(args.file, "design file")
    if args.recipe is not None:
        check_input_file(args.recipe, "recipe")
    # on use: `softjax --help` imports every command module (start-up time)
    import dataclasses
    import json

    import numpy as np

    from softjax import __version__
    from softjax.actuator import designfile, tolerance
    from softjax.actuator.optimise import evaluate_given
    from softjax.actuator.run import simulation_of, tolerance_of
    from softjax.actuator.segments import ElastomerModels
    from softjax.actuator.targets import published
    from softjax.core import units
    from softjax.core.errors import DesignFileError
    from softjax.core.optim import Heartbeat
    from softjax.io.jsonio import write_json
    from softjax.io.outputs import OutputSet
    from softjax.plots import recipe as recipe_figures
    from softjax.plots import tolerance as tolerance_plot
    from softjax.plots import use_agg
    from softjax.reports import tolerance as tolerance_report

    use_agg()
    df = designfile.load(args.file)
    pb = df.problem(ElastomerModels(df.actuator.materials), args.targets)
    tol = df.tolerances or tolerance.Tolerances()
    if args.samples is not None:
        tol = dataclasses.replace(tol, samples=args.samples)
    if args.seed is not None:
        tol = dataclasses.replace(tol, seed=args.seed)
    if args.recipe is not None:
        with open(args.recipe, encoding="utf-8") as f:
            rec = json.load(f)
        alpha, l0, P = tolerance.design_of_recipe(pb, rec)
        what = f"recipe {args.recipe}"
    else:
        pub = published(pb.actuator)
        if pub is None or pb.targets.pressures_kpa is None:
            raise DesignFileError(f"{args.file}: no published design (published_alpha_deg / "
                                  "published_length_mm of every segment) or no targets pressures_kpa: pass "
                                  "--recipe recipe.json")
        P = units.kpa_to_mpa(np.asarray(pb.targets.pressures_kpa))
        alpha, l0 = units.deg_to_rad(pub[0]), pub[1]
        what = "the file's published design at the target pressures"
    say = None if args.quiet else (lambda s: print(s, flush=True))
    print(f"softjax tolerance: {df.name} ({args.file}), {what}, {tol.samples} samples", flush=True)
    # the problem's one compiled design program (every initial length given)
    ev = evaluate_given(pb, np.asarray(alpha), np.asarray(l0, float), np.asarray(P))
    an = tolerance_of(pb, ev, tol, verbose=say)
    block = tolerance_report.report(an, args.top)
    out = {"schema": "softjax.tolerance/1", "softjax_version": __version__, "design_file": str(args.file),
           "name": df.name, "target_set": args.targets, "design": what,
           "design_values": {"segments": [s.name for s in pb.actuator.segments],
                             "alpha_deg": np.degrees(ev.alpha).tolist(), "initial_length_mm": ev.l0.tolist(),
                             "pressures_kpa": (1e3 * ev.pressures).tolist()},
           **block}
    figs = []
    if not args.no_plots:
        with Heartbeat(say, "drawing the tolerance figures", "figures drawn in {s:.1f} s", short="drawing"):
            sim = simulation_of(pb, ev)
            named = dict(recipe_figures.figures(pb, sim, title=f"{df.name} (fabrication tolerances)",
                                                bands=tolerance_plot.sample_chains(an)))
            # on use: `softjax --help` imports every command module (start-up time)
            import matplotlib.pyplot as plt

            plt.close(named.pop("errors.png"))
            figs = [("tolerance_3d.png", named["configurations_3d.png"]),
                    ("tolerance_2d.png", named["configurations_2d.png"])]
    with Heartbeat(say, f"writing {1 + len(figs)} file(s) to {args.out}", "written in {s:.1f} s",
                   short="writing"), OutputSet(args.out) as tmp:
        written(write_json(out, tmp / "tolerance.json"))
        pngs = save_figures(figs, tmp, recipe_figures.DPI)
    for c in block["configurations"]:
        def mc(v):
            return "-" if v is None else format(v, ".3g")

        cells = ", ".join(f"{o['name']} {o['quantity']} {o['sd_linearised']:.3g}/{mc(o['sd_monte_carlo'])} "
                          f"{o['unit']}" for o in c["outputs"])
        print(f"P = {c['pressure_kpa']:.1f} kPa, 1 sigma linearised/Monte Carlo: {cells}")
    rows = sorted(((con["effect"], con["sentence"]) for row in block["sensitivity"] if row["unit"] == "deg"
                   for con in row["contributions"]), reverse=True)[:5]
    for _, s in rows:
        print(f"  {s}")
    print(f"{block['spread_note']}; feasible fraction {block['feasible_fraction']:.3f}")
    print(f"wrote {args.out / 'tolerance.json'}" + "".join(f", {p.name}" for p in pngs)
          + f" ({time.perf_counter() - t0:.1f} s in all)")
    print(_result(block), flush=True)
    return 0


def _sig3(v: float) -> str:
    """3 significant digits, trailing zeros kept (2.00, 10.0, 0.0123)."""
    t = format(v, "#.3g")
    return t[:-1] if t.endswith(".") else t


def _result(block) -> str:
    """The one ``RESULT:`` line: per measured quantity (link mm, bend deg, twist deg) the largest 1 sigma
    over every configuration, linearised (with the measure and pressure where it occurs) and Monte Carlo
    (3 significant digits, as the table), and how many Monte Carlo samples were feasible."""
    largest = {}  # quantity -> [unit, (sd_lin, name, P) or None, sd_mc or None]
    for c in block["configurations"]:
        for o in c["outputs"]:
            q = largest.setdefault(o["quantity"], [o["unit"], None, None])
            if o["sd_linearised"] is not None and (q[1] is None or o["sd_linearised"] > q[1][0]):
                q[1] = (o["sd_linearised"], o["name"], c["pressure_kpa"])
            if o["sd_monte_carlo"] is not None and (q[2] is None or o["sd_monte_carlo"] > q[2]):
                q[2] = o["sd_monte_carlo"]
    parts = []
    for quantity, (unit, lin, mc) in largest.items():
        lin_txt = "-" if lin is None else f"{_sig3(lin[0])} {unit} ({lin[1]} at {lin[2]:.1f} kPa)"
        mc_txt = "-" if mc is None else f"{_sig3(mc)} {unit}"
        parts.append(f"{quantity} {lin_txt} / {mc_txt}")
    n, k = block["samples"], block["feasible_samples"]
    return (f"RESULT: largest 1 sigma over {len(block['configurations'])} configurations, linearised / "
            f"Monte Carlo: {'; '.join(parts)}; {k} of {n} Monte Carlo samples feasible"
            + ("" if block["nominal_ok"] else "; the nominal design is NOT ok at every configuration"))


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="python -m softjax.cli.tolerance")
    add_arguments(parser)
    return run(parser.parse_args(argv))


if __name__ == "__main__":
    sys.exit(main())
