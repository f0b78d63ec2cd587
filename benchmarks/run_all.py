"""Every speed target of the project in one run, printed side by side (issue 13).

Rows (each from the benchmark module named, see its docstring for what exactly is timed):

1. +-alpha tube extension map 181 x 81 via ``softjax.maps.extension_map`` (Smooth-Sil 950, limit
   curve, stability, admissibility) vs plain NumPy vectorised over all states at once doing the same
   work (benchmarks/_numpy_batched.py; benchmarks/tube.py ``map_row``);
2. tube ramp alone 181 x 81 (Elastosil, 0..40 kPa) vs the same batched NumPy, states only
   (benchmarks/tube.py ``ramp_row``);
3. bending kappa(P) 91 x 81 vs batched NumPy doing the same work: the per-angle limit search, then Newton
   with the analytic dM/dkappa from a Hermite fill (benchmarks/_numpy_batched.py ``bend_map``,
   benchmarks/bending.py);
4. index-finger design optimisation, after compilation and including it, vs SciPy least_squares with
   finite differences; and the cost of the design gradient over one forward evaluation (benchmarks/design.py);
5. textile 50 x 60 hoop states (the untwisted system, ``Options(twist=False)``, as the textile map solves
   it) vs plain NumPy vectorised over all states at once doing the same work: the volume path, P_crit and
   every pressure state (benchmarks/_numpy_textile.py ``solve_grid``, benchmarks/textile.py)

The per-state loops of the earlier baselines are still timed and printed in the notes.

then one table: row | softjax per state | baseline per state (its own measured time) | ratio
(baseline / softjax; for the gradient row Jacobian / forward) | max |difference| | note. Then the kernel
sizes (benchmarks/kernels.py: flops per state of one tube residual + Jacobian and of one stability
check, jaxpr equation counts, compile times). Finally the fresh-process latencies of the eager API
and the design CLI, empty vs warm compilation cache (benchmarks/latency.py).

Compile times here are real compilations: the persistent cache is off in this process
(``SOFTJAX_NO_CACHE=1`` unless set otherwise); latency.py turns it on explicitly in its subprocesses.

    python benchmarks/run_all.py            # full grids and every latency case (~15-30 min on 2 cores)
    python benchmarks/run_all.py --quick    # small grids / baseline subsets, latency of the model calls
    python benchmarks/run_all.py --no-latency
"""

from __future__ import annotations

import argparse
import sys
import time
import traceback
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

import _common  # noqa: E402  (sets SOFTJAX_NO_CACHE before softjax is imported)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="small grids and baseline subsets (smoke run)")
    ap.add_argument("--no-latency", action="store_true", help="skip the fresh-process latency table")
    ap.add_argument("--rows", nargs="+", default=["map", "ramp", "bending", "design", "textile"],
                    choices=["map", "ramp", "bending", "design", "textile"])
    a = ap.parse_args()
    t_start = time.perf_counter()

    import bending
    import design
    import textile
    import tube

    import softjax  # noqa: F401

    print(f"softjax benchmarks ({'quick' if a.quick else 'full'}): {_common.machine_line()}", flush=True)
    jobs = {
        "map": lambda: [tube.map_row(a.quick)],
        "ramp": lambda: [tube.ramp_row(a.quick)],
        "bending": lambda: [bending.bending_row(a.quick)],
        "design": lambda: design.design_rows(a.quick),
        "textile": lambda: [textile.textile_row(a.quick)],
    }
    rows = []
    for name in a.rows:
        print(f"\n== {name}", flush=True)
        t0 = time.perf_counter()
        try:
            rows += jobs[name]()
        except Exception as exc:  # report and go on: one broken row must not hide the others
            traceback.print_exc()
            rows.append({"row": name, "note": f"FAILED: {type(exc).__name__}: {exc}"[:100]})
        print(f"   ({time.perf_counter() - t0:.0f} s)", flush=True)

    print()
    print("Speed targets side by side: per state; baseline = its own measured time; ratio = baseline /")
    print("softjax ('design gradient / forward': Jacobian time / forward time); design rows: whole runs")
    _common.print_table(rows)

    print("\n== kernel sizes (XLA flops per state and evaluation, jaxpr equations, compile times)",
          flush=True)
    import kernels

    kernels.main()

    if not a.no_latency:
        import latency

        cases = ("tube.state", "tube.limit", "bending.state", "textile.state") if a.quick else latency.CASES
        print(f"\n== latency ({', '.join(cases)}; fresh subprocesses)", flush=True)
        latency.latency(cases)
        if a.quick:
            print("(design_file and the CLI: python benchmarks/latency.py --cases design_file cli)")
    else:
        print("\nlatency: python benchmarks/latency.py")
    print(f"\nrun_all wall time {time.perf_counter() - t_start:.0f} s")


if __name__ == "__main__":
    main()
