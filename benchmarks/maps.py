"""Design-space map throughput, sharding, memory and time-to-first-map.

    python benchmarks/maps.py            # everything (several minutes on 2 cores)
    python benchmarks/maps.py --quick    # skip the 1000 x 1000 sweep

Prints, for each standard map: states per second on 1 and on 4 forced CPU devices
(XLA_FLAGS=--xla_force_host_platform_device_count=4, each in a fresh process; the timed call is the
second one, after compilation) and the max |difference| between the two; the peak resident memory
of a 1000 x 1000 extension map (fresh process, ru_maxrss); and the wall time of a fresh
``python -c`` process that imports softjax and makes its first tube map (cold and with the
persistent compilation cache warm).
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time

GRIDS = {"extension": (64, 100), "twist": (64, 100), "bending": (64, 100), "textile": (8, 40)}
RANGES = {"extension": (5, 85, 0, 80), "twist": (5, 85, 0, 80), "bending": (5, 85, 0, 80),
          "textile": (10, 30, 0, 300)}

WORKER = r"""
import json, sys, time, resource
import numpy as np
import jax
from softjax import maps
name, nx, ny, out = sys.argv[1], int(sys.argv[2]), int(sys.argv[3]), sys.argv[4]
x0, x1, y0, y1 = json.loads(sys.argv[5])
x, y = np.linspace(x0, x1, nx), np.linspace(y0, y1, ny)
t = time.perf_counter(); maps.standard_map(name, x, y, progress=False); first = time.perf_counter() - t
t = time.perf_counter(); r = maps.standard_map(name, x, y, progress=False); second = time.perf_counter() - t
np.save(out, r.outputs[maps.STANDARD_OUTPUT[name]])
print(json.dumps({"first": first, "second": second, "states": nx * ny, "devices": len(jax.devices()),
                  "rss_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024}))
"""

BIG = r"""
import json, sys, time, resource
import numpy as np
from softjax import maps
n = int(sys.argv[1])
t = time.perf_counter()
r = maps.extension_map(np.linspace(5, 85, n), np.linspace(0, 80, n), progress=True)
el = time.perf_counter() - t
rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
print(json.dumps({"seconds": el, "states": n * n, "rss_mb": rss,
                  "masked": int(r.mask.sum()), "not_converged": int(r.not_converged.sum())}))
"""

FIRST = ("import time; t=time.perf_counter(); import numpy as np; import softjax;"
         " from softjax import maps;"
         " r = maps.twist_map(np.linspace(5, 85, 21), np.linspace(0, 80, 21), progress=False);"
         " print(time.perf_counter() - t)")


def run(code, args, env=None, timeout=3600):
    # compile times are real compilations, except where a run passes its own cache (SOFTJAX_CACHE_DIR)
    e = dict(os.environ, JAX_PLATFORMS="cpu", SOFTJAX_NO_CACHE="1")
    e.update(env or {})
    p = subprocess.run([sys.executable, "-c", code, *args], capture_output=True, text=True, env=e,
                       timeout=timeout)
    if p.returncode != 0:
        raise RuntimeError(p.stderr[-3000:])
    return p.stdout.strip().splitlines()[-1]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--n", type=int, default=1000)
    ap.add_argument("--maps", nargs="+", default=list(GRIDS))
    a = ap.parse_args()
    import numpy as np

    tmp = tempfile.mkdtemp()
    print(f"{'map':10s} {'grid':>9s} {'1 dev st/s':>11s} {'4 dev st/s':>11s} {'ratio':>6s}"
          f" {'compile+1st s':>14s} {'max|1-4|':>9s}")
    for name in a.maps:
        nx, ny = GRIDS[name]
        res = {}
        for nd in (1, 4):
            env = {"XLA_FLAGS": f"--xla_force_host_platform_device_count={nd}"}
            out = os.path.join(tmp, f"{name}_{nd}.npy")
            res[nd] = json.loads(run(WORKER, [name, str(nx), str(ny), out, json.dumps(RANGES[name])], env))
            res[nd]["v"] = np.load(out)
        v1, v4 = res[1]["v"], res[4]["v"]
        same_mask = np.array_equal(np.isnan(v1), np.isnan(v4))
        diff = np.nanmax(np.abs(v1 - v4)) if same_mask else float("inf")
        r1, r4 = (res[d]["states"] / res[d]["second"] for d in (1, 4))
        print(f"{name:10s} {nx:4d}x{ny:<4d} {r1:11.0f} {r4:11.0f} {r4 / r1:6.2f}"
              f" {res[1]['first']:14.1f} {diff:9.1e}", flush=True)
    cache = {"SOFTJAX_NO_CACHE": "0", "SOFTJAX_CACHE_DIR": tempfile.mkdtemp()}
    t_nocache = float(run(FIRST, []))
    t_cold = float(run(FIRST, [], cache))
    t_warm = float(run(FIRST, [], cache))
    print(f"first tube map (21x21 twist) in a fresh process: {t_nocache:.1f} s (no cache), {t_cold:.1f} s "
          f"(empty persistent cache), {t_warm:.1f} s (warm persistent cache); target <= 15 s")
    if not a.quick:
        d = json.loads(run(BIG, [str(a.n)]))
        print(f"{a.n}x{a.n} extension map: {d['seconds']:.0f} s, {d['states'] / d['seconds']:.0f} "
              f"states/s, peak RSS {d['rss_mb']:.0f} MB, {d['masked']} masked cells "
              f"({d['not_converged']} not converged)")


if __name__ == "__main__":
    t0 = time.perf_counter()
    main()
    print(f"benchmark wall time {time.perf_counter() - t0:.0f} s")
