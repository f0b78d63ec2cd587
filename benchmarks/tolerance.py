"""Tolerance propagation and robust design of the index finger (softjax.actuator.tolerance).

Prints (not a timed test):

* Monte Carlo of 1000 samples of the published index-finger design in one compiled, vmapped call:
  its compile time and its wall time after compilation (second call);
* linearised propagation (jacfwd of every measure with respect to the d tolerances): compile and call;
* linearised and Monte Carlo 1 sigma at small (0.1 x) and the file's tolerances (largest |MC/lin - 1|);
* robust vs nominal design cost: the nominal optimisation (``softjax.actuator.run.design`` with the file's
  starts and iteration limit, compile included) and the robust optimisation from its optimum (the
  file's ``robust_mode``, compile included), their ratio (goal <= 20), and the comparison under the same
  fresh 1000 samples.

    python benchmarks/tolerance.py           # everything
    python benchmarks/tolerance.py --quick   # no robust design
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
import _common  # noqa: E402,F401  (sets SOFTJAX_NO_CACHE before softjax is imported)
import jax  # noqa: E402

jax.config.update("jax_enable_x64", True)

import numpy as np  # noqa: E402

from softjax.actuator import designfile, tolerance  # noqa: E402
from softjax.actuator.segments import ElastomerModels  # noqa: E402
from softjax.actuator.targets import published  # noqa: E402
from softjax.core import units  # noqa: E402
from softjax.reports import tolerance as tolerance_report  # noqa: E402

FILE = Path(__file__).resolve().parents[1] / "designs" / "index_finger.toml"


def timed(run):
    """(``run()``, its wall seconds)."""
    t0 = time.perf_counter()
    out = run()
    return out, time.perf_counter() - t0


def main(argv=None) -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true", help="skip the robust design")
    args = ap.parse_args(argv)
    df = designfile.load(FILE)
    pb = df.problem(ElastomerModels(df.actuator.materials))
    a, L = published(pb.actuator)
    P = units.kpa_to_mpa(np.asarray(pb.targets.pressures_kpa, float))
    ev = jax.tree_util.tree_map(np.asarray, jax.jit(pb.evaluate_design)(units.deg_to_rad(a), L, P))
    tol = df.tolerances
    comps = tolerance.components(tol, pb.actuator)
    D = tolerance.sample(comps, 1000, 0)
    # the results carry no timings: the compiled programs and their calls are timed here, the caller
    _, c_mc = timed(lambda: tolerance.monte_carlo_program(pb, ev, D))
    _, w_mc1 = timed(lambda: tolerance.monte_carlo(pb, ev, D))
    _, w_mc2 = timed(lambda: tolerance.monte_carlo(pb, ev, tolerance.sample(comps, 1000, 7)))
    print(f"Monte Carlo, 1000 samples, one compiled call: compile {c_mc:.1f} s, first call "
          f"{w_mc1:.2f} s, second call {w_mc2:.2f} s ({1e3 * w_mc2 / 1000:.2f} ms/sample, "
          f"{len(comps.names)} tolerances, {ev.pressures.size} configurations)")
    _, c_lin = timed(lambda: tolerance.linearised_program(pb, ev, comps))
    tolerance.linearised(pb, ev, comps)
    _, w_lin2 = timed(lambda: tolerance.linearised(pb, ev, comps))
    print(f"linearised (jacfwd, d = {len(comps.names)}): compile {c_lin:.1f} s, "
          f"call {w_lin2:.3f} s")
    for f in (0.1, 1.0, 3.0):
        an = tolerance.analyse(pb, ev, tol.scaled(f))
        k = an.linear.sd > 1e-6
        r = an.stats.sd[k] / an.linear.sd[k]
        print(f"tolerances x{f:g}: MC/linearised 1 sigma in [{r.min():.3f}, {r.max():.3f}], feasible "
              f"{np.mean(an.mc.feasible):.3f}")
    if args.quick:
        return 0
    from softjax.actuator.run import design, robust

    t0 = time.perf_counter()
    pb_n, ev_n, sim_n, res_n = design(df, pb.models, verbose=None)
    t_nom = time.perf_counter() - t0
    t0 = time.perf_counter()
    rp, ev_r, sim_r, res_r = robust(pb_n, res_n, tol, df.robust_mode)
    t_rob = time.perf_counter() - t0
    print(f"nominal design ({len(res_n.value)} starts, compile included): {t_nom:.1f} s; robust design "
          f"({df.robust_mode}, from the nominal optimum, compile included): {t_rob:.1f} s; ratio "
          f"{t_rob / t_nom:.2f} (goal <= 20)")
    c = tolerance_report.compare(pb_n, ev_n, ev_r, tol, robust=rp)
    a, b = c["nominal"], c["robust"]
    print(f"under the same 1000 fresh samples: expected squared error nominal {a['expected_sq_error']:.2f}, "
          f"robust {b['expected_sq_error']:.2f} (ratio {c['expected_sq_error_ratio']:.3f}); nominal error "
          f"{a['nominal_sq_error']:.3g} -> {b['nominal_sq_error']:.3g}; mean 1 sigma links "
          f"{a['mean_sd']['link']:.3f} -> {b['mean_sd']['link']:.3f} mm, bends {a['mean_sd']['bend']:.3f} "
          f"-> {b['mean_sd']['bend']:.3f} deg; feasible {a['feasible_fraction']:.3f} / "
          f"{b['feasible_fraction']:.3f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
