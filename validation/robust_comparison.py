"""The robust design modes side by side on the shipped index finger and thumb (docs/physics.md section 5.8).

For each design file (designs/index_finger.toml, designs/thumb.toml, their ``[tolerances]``): the nominal
design (``softjax.actuator.run.design``: the file's starts and optimiser), then from its optimum the three
robust designs of :func:`softjax.actuator.tolerance.robust_design`:

* ``linearised``: Levenberg-Marquardt on mean + linearised variance;
* ``samples``: Levenberg-Marquardt on the average over K = 64 fixed common-random-number samples;
* ``stochastic``: Adam (optax) on fresh samples every step (:mod:`softjax.actuator.tolerance.stochastic`,
  the file's ``robust_batch`` / ``robust_steps`` / ``robust_learning_rate`` / ``robust_schedule`` or
  their defaults);
* ``linearised_inside``: the linearised mode again, from the nominal optimum moved 1 % of each range
  inside its bounds. The nominal thumb has fibre angles exactly on their lower bound, where the sine
  transform's slope is 0 and Levenberg-Marquardt does not move them. This row shows how much of the
  stochastic design's gain comes from Adam leaving such a point.

Every design is then evaluated on the SAME ``--samples`` (10,000) fresh samples of the tolerance
distribution (NumPy PCG64, seed :data:`SEED`: none of them is a sample any robust objective saw), by one
compiled Monte Carlo call per design (:func:`softjax.actuator.tolerance.monte_carlo`). Reported per design:
the expected squared error (mean over the feasible samples of the links objective sum r^2, weights 1 per
mm and 1 per deg, so mm^2 + deg^2) with its standard error, the difference to the stochastic design on
the same samples (paired, with its standard error), the 90th percentile, the nominal error (sum r^2 at
delta = 0: what the design pays when built exactly), the feasible fraction, and the optimisation's wall
time (the nominal design's multi-start optimisation; a robust design's own optimisation from the
nominal optimum). Wall times depend on the machine's load and on whether the compiled programs were on
disk already (``--repeat``: every optimisation run twice, both times reported; the second is warm).

Writes (``--out``, default validation/out/):

* ``robust_comparison.json``: every number of the table, the settings, the stochastic design's loss
  per step and its independent-sample estimate;
* ``robust_stochastic.png``: per finger, the stochastic design's batch loss against the step (each
  step's mean over its fresh samples, and a running mean), its independent-sample estimate with the
  standard error at the last step, and the 10,000-sample estimates of every design as lines.

Run: ``.venv/bin/python validation/robust_comparison.py`` (minutes: the thumb's robust designs dominate);
``--quick`` for a smoke run (index finger, 40 steps, 1000 samples).
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import pathlib
import time

import numpy as np

import softjax  # noqa: F401  (float64)
from softjax.actuator import designfile, tolerance
from softjax.actuator.run import design
from softjax.actuator.segments import ElastomerModels
from softjax.actuator.tolerance import stochastic
from softjax.core.transforms import to_bounded
from softjax.reports import tolerance as tolerance_report

ROOT = pathlib.Path(__file__).resolve().parents[1]
FILES = {"index finger": ROOT / "designs" / "index_finger.toml", "thumb": ROOT / "designs" / "thumb.toml"}
SEED = 20_240_601
"""NumPy seed of the common evaluation samples (the robust samples use seed 1, the stochastic mode
jax.random keys)."""
K = 64
MODES = ("nominal", "linearised", "samples", "stochastic", "linearised_inside")
"""The designs compared: the nominal one, the three robust modes from the nominal optimum, and the
linearised mode from the nominal optimum moved 1 % of each range inside its bounds (:data:`INSIDE`):
a design variable exactly on a bound sits where the sine transform's slope dx/du is 0, and
Levenberg-Marquardt does not move it from there."""
INSIDE = 1e-2
UNIT = "mm^2 + deg^2"


def _timed(f, repeat: bool):
    t = time.perf_counter()
    out = f()
    first = time.perf_counter() - t
    warm = None
    if repeat:
        t = time.perf_counter()
        out = f()
        warm = time.perf_counter() - t
    return out, first, warm


def designs(path, repeat: bool, steps: int | None, say):
    """The four designs of one file: {mode: (evaluation, wall s first, wall s warm)} and the stochastic
    result with its timing (stochastic.Timing)."""
    df = designfile.load(path)
    tol = df.tolerances or tolerance.Tolerances()
    if steps is not None:
        tol = dataclasses.replace(tol, robust_steps=steps)
    models = ElastomerModels(df.actuator.materials)
    (pb, ev, _, res), t1, t2 = _timed(lambda: design(df, models, verbose=None), repeat)
    say(f"  nominal: {res.message[res.best]} ({t1:.1f} s)")
    out = {"nominal": (ev, t1, t2)}
    u0 = np.asarray(res.u[res.best])[None]
    for mode in ("linearised", "samples"):
        run = lambda m=mode: tolerance.robust_design(pb, u0, tol, 60, mode=m, K=K)
        (rp, r, e), t1, t2 = _timed(run, repeat)
        say(f"  {mode}: {r.message[r.best]} ({t1:.1f} s)")
        out[mode] = (e, t1, t2)
    (st, st_timing), t1, t2 = _timed(lambda: stochastic.timed_design(pb, u0, tol), repeat)
    say(f"  stochastic: {st.opt.message[0]} ({t1:.1f} s)")
    out["stochastic"] = (st.evaluation, t1, t2)
    x = np.asarray(to_bounded(pb.variables, u0[0]))
    on = [v.name for v, xi, ui in zip(pb.variables, x, u0[0]) if abs(np.cos(ui)) < 1e-6]
    say(f"  nominal variables on a bound (|cos u| < 1e-6): {', '.join(on) or 'none'}")
    u_in = pb.u_from_x(x, margin=INSIDE)[None]
    run = lambda: tolerance.robust_design(pb, u_in, tol, 60, mode="linearised")
    (rp, r, e), t1, t2 = _timed(run, repeat)
    say(f"  linearised, from {100 * INSIDE:g} % inside the bounds: {r.message[r.best]} ({t1:.1f} s)")
    out["linearised_inside"] = (e, t1, t2)
    return df, pb, tol, out, (st, st_timing), on


def design_values(pb, ev) -> dict:
    """The design's variables in user units (deg, mm, kPa), by name, and every initial length (mm)."""
    out = {}
    for v in pb.variables:
        if v.kind == "alpha":
            out[f"{v.name} deg"] = float(np.degrees(ev.alpha[v.segment]))
        elif v.kind == "length":
            out[f"{v.name} mm"] = float(ev.l0[v.segment])
        else:
            out[f"{v.name} kPa"] = float(1e3 * ev.pressures[v.config])
    out.update({f"l0[{s.name}] mm": float(x) for s, x in zip(pb.actuator.segments, ev.l0)})
    return out


def evaluate(pb, tol, out, S: int) -> dict:
    """Every design on the same S samples: statistics of sum r^2 over the feasible samples."""
    comps = tolerance.components(tol, pb.actuator)
    D = tolerance.sample(comps, S, SEED)
    errs, rows = {}, {}
    for mode, (ev, t1, t2) in out.items():
        mc = tolerance.monte_carlo(pb, ev, D)
        e = np.sum(mc.residuals**2, axis=1)
        errs[mode] = (e, mc.feasible)
        f = e[mc.feasible]
        r0 = np.asarray(ev.residuals, float)
        rows[mode] = {"expected_sq_error": float(f.mean()),
                      "standard_error": float(f.std(ddof=1) / math.sqrt(f.size)),
                      "sq_error_p90": float(np.percentile(f, 90)), "nominal_sq_error": float(r0 @ r0),
                      "feasible_fraction": float(np.mean(mc.feasible)), "wall_s": float(t1),
                      "wall_s_warm": None if t2 is None else float(t2), "design": design_values(pb, ev)}
    e_s, ok_s = errs["stochastic"]
    for mode, (e, ok) in errs.items():  # paired: the same samples, both feasible
        both = ok & ok_s
        d = e[both] - e_s[both]
        rows[mode]["minus_stochastic"] = float(d.mean())
        se = float(d.std(ddof=1) / math.sqrt(d.size)) if mode != "stochastic" else 0.0
        rows[mode]["minus_stochastic_se"] = se
    return rows


def table(name: str, rows: dict, S: int) -> str:
    head = (f"{name}: {S} common fresh samples; errors are the links objective sum r^2 ({UNIT}; "
            "weights 1 per mm, 1 per deg)\n"
            f"{'design':17s} {'E[sum r^2]':>11s} {'± se':>6s} {'- stochastic':>13s} {'± se':>6s} {'p90':>8s} "
            f"{'nominal':>9s} {'feasible':>8s} {'wall s':>7s} {'warm s':>7s}")
    lines = [head]
    for mode in MODES:
        r = rows[mode]
        warm = "-" if r["wall_s_warm"] is None else f"{r['wall_s_warm']:.1f}"
        lines.append(f"{mode:17s} {r['expected_sq_error']:11.2f} {r['standard_error']:6.2f} "
                     f"{r['minus_stochastic']:+13.2f} {r['minus_stochastic_se']:6.2f} "
                     f"{r['sq_error_p90']:8.1f} {r['nominal_sq_error']:9.3g} {r['feasible_fraction']:8.4f} "
                     f"{r['wall_s']:7.1f} {warm:>7s}")
    return "\n".join(lines)


def figure(blob: dict, path: pathlib.Path):
    """The figure from the JSON ``blob`` (:func:`main` writes it; ``--figure-only`` reads it back)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    results = blob["designs"]
    S = blob["samples"]
    fig, axs = plt.subplots(1, len(results), figsize=(7.2 * len(results), 5.6), layout="constrained",
                            squeeze=False)
    colours = {"nominal": "C7", "linearised": "C0", "samples": "C2", "stochastic": "C3",
               "linearised_inside": "C1"}
    for ax, (name, res) in zip(axs[0], results.items()):
        st, rows = res["stochastic"], res["rows"]
        est = st["independent_estimate"]
        F = np.asarray(st["loss_per_step"], float)
        t = np.arange(1, F.size + 1)
        w = max(1, F.size // 20)
        run = np.convolve(F, np.ones(w) / w, mode="valid")
        ax.plot(t, F, color="C3", alpha=0.25, lw=0.8,
                label=f"batch loss ({st['batch']} fresh samples)")
        ax.plot(t[w - 1:], run, color="C3", lw=1.8, label=f"running mean ({w} steps)")
        ax.errorbar([F.size], [est["expected_sq_error"]], yerr=[est["standard_error"]], fmt="o", color="k",
                    capsize=4, zorder=5, label=f"final, {est['samples']} indep. samples ± se")
        for mode in MODES:
            r = rows[mode]
            ls = {"stochastic": "-", "linearised_inside": ":"}.get(mode, "--")
            ax.axhline(r["expected_sq_error"], color=colours[mode], ls=ls,
                       lw=1.0, label=f"{mode}: {r['expected_sq_error']:.1f} ± {r['standard_error']:.1f}")
        ax.axvspan(st["average_from_step"] + 1, F.size, color="C3", alpha=0.06, lw=0,
                   label="averaged steps")
        lo = min(np.percentile(F, 2), min(r["expected_sq_error"] for r in rows.values()))
        hi = max(np.percentile(F, 98), max(r["expected_sq_error"] for r in rows.values()))
        ax.set_ylim(lo - 0.1 * (hi - lo), hi + 0.75 * (hi - lo))  # headroom for the legend
        ax.set(xlabel="step", ylabel=f"expected squared error E[sum r^2] [{UNIT}]",
               title=f"{name}: stochastic robust design (Adam, lr {st['learning_rate']:g}, "
                     f"{st['schedule']}, {st['steps']} steps)\nlines: every design on {S} common fresh "
                     "samples (± se)")
        ax.legend(fontsize=7.5, loc="upper center", ncol=2, framealpha=0.95)
    fig.savefig(path, dpi=130)
    plt.close(fig)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--samples", type=int, default=10_000, help="common evaluation samples (default 10000)")
    ap.add_argument("--out", default=str(ROOT / "validation" / "out"), help="output folder")
    ap.add_argument("--repeat", action="store_true", help="run every optimisation twice (warm wall times)")
    ap.add_argument("--quick", action="store_true", help="smoke run: index finger, 40 steps, 1000 samples")
    ap.add_argument("--only", choices=tuple(FILES), default=None, help="one design file only")
    ap.add_argument("--figure-only", action="store_true",
                    help="redraw the figure from the JSON of an earlier run (no design, no samples)")
    args = ap.parse_args(argv)
    out = pathlib.Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    if args.figure_only:
        figure(json.loads((out / "robust_comparison.json").read_text(encoding="utf-8")),
               out / "robust_stochastic.png")
        print(f"wrote {out / 'robust_stochastic.png'}")
        return 0
    files = {"index finger": FILES["index finger"]} if args.quick else FILES
    if args.only:
        files = {args.only: FILES[args.only]}
    S = 1000 if args.quick else args.samples
    blob = {"samples": S, "seed": SEED, "unit": UNIT, "K": K, "designs": {}}
    for name, path in files.items():
        print(f"{name} ({path.relative_to(ROOT)}):", flush=True)
        t0 = time.perf_counter()
        say = lambda s: print(s, flush=True)
        df, pb, tol, des, (st, st_timing), on = designs(path, args.repeat, 40 if args.quick else None, say)
        rows = evaluate(pb, tol, des, S)
        print(table(name, rows, S), flush=True)
        print(f"  ({time.perf_counter() - t0:.0f} s for {name})", flush=True)
        blob["designs"][name] = {"file": str(path.relative_to(ROOT)), "rows": rows, "on_bound_at_start": on,
                                 "stochastic": {**tolerance_report.stochastic_details(st, st_timing),
                                                "message": st.opt.message[0], "status": st.opt.status[0]},
                                 "tolerances": tol.as_dict()}
    (out / "robust_comparison.json").write_text(json.dumps(blob, indent=1, allow_nan=False), encoding="utf-8")
    figure(blob, out / "robust_stochastic.png")
    print(f"wrote {out / 'robust_comparison.json'}, {out / 'robust_stochastic.png'}")
    print("wall times: this machine is shared (2 cores, other jobs running): treat them as rough; 'wall s' "
          "includes tracing / compiling or loading the programs from disk, 'warm s' (--repeat) a second run "
          "in the same process")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
