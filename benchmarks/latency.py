"""Latency of the eager API and the design CLI in a fresh process, with an empty and a warm compilation cache.

Each case runs in its own fresh ``python`` subprocess, twice with the same new, empty cache folder
(``SOFTJAX_CACHE_DIR=<tmp>``): the first run compiles (and fills the cache), the second is a fresh process
that finds it warm. Per case it prints the import time (``import softjax``), the first call and a repeated
call with new values of the same shapes, empty vs warm:

    tube.state        tube.state(tube.make_params((30,), "Dragon Skin 10"), 20 kPa), then alpha 35, 15 kPa
    tube.limit        tube.limit_pressure(params) (internal units, as the library exposes it), then alpha 35
    bending.state     bending.state(bending.make_params(alpha_deg=(5, -5)), 50 kPa), then +-7 deg, 40 kPa
    textile.state     textile.state(textile.make_params(), 20 kPa), then 25 kPa
    design_file       softjax.actuator.design_file("designs/index_finger.toml"), then again (same file)
    design_file.new   the same first call, then a design of the same shape with new values (the file's
                      ``grasp`` target set: same layout and number of configurations, other targets)
    CLI design        wall time of ``softjax design designs/index_finger.toml --out <tmp>`` (whole process)

If the library predates its persistent cache (``softjax._config.CACHE_DIR`` missing), the worker turns
JAX's cache on in the same folder itself, so the script works either way.

    python benchmarks/latency.py                 # every case
    python benchmarks/latency.py --cases tube.state bending.state
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

WORKER = r"""
import json, os, sys, time
t0 = time.perf_counter()
import softjax
t_import = time.perf_counter() - t0
cache = getattr(getattr(softjax, "_config", None), "CACHE_DIR", "absent")
if cache == "absent":  # a library without its own cache: configure JAX's in the same folder
    import jax
    jax.config.update("jax_compilation_cache_dir", os.environ["SOFTJAX_CACHE_DIR"])
    jax.config.update("jax_persistent_cache_min_compile_time_secs", 0.05)
    cache = os.environ["SOFTJAX_CACHE_DIR"] + " (set by the benchmark)"
import jax
from softjax import bending, textile, tube
case = sys.argv[1]
if case == "tube.state":
    p1 = tube.make_params((30.0,), elastomer="Dragon Skin 10")
    p2 = tube.make_params((35.0,), elastomer="Dragon Skin 10")
    first, again = (lambda: tube.state(p1, 20.0)), (lambda: tube.state(p2, 15.0))
elif case == "tube.limit":
    p1 = tube.make_params((30.0,), elastomer="Dragon Skin 10")
    p2 = tube.make_params((35.0,), elastomer="Dragon Skin 10")
    first = lambda: jax.block_until_ready(tube.limit_pressure(p1))
    again = lambda: jax.block_until_ready(tube.limit_pressure(p2))
elif case == "bending.state":
    first = lambda: bending.state(bending.make_params(alpha_deg=(5.0, -5.0)), pressure_kpa=50.0)
    again = lambda: bending.state(bending.make_params(alpha_deg=(7.0, -7.0)), pressure_kpa=40.0)
elif case == "textile.state":
    first = lambda: textile.state(textile.make_params(), pressure_kpa=20.0)
    again = lambda: textile.state(textile.make_params(), pressure_kpa=25.0)
elif case == "design_file":
    from softjax.actuator import design_file
    first = again = lambda: design_file(sys.argv[2])[3].status
elif case == "design_file.new":
    from softjax.actuator import design_file
    first = lambda: design_file(sys.argv[2])[3].status
    again = lambda: design_file(sys.argv[2], targets="grasp")[3].status
else:
    raise SystemExit(f"unknown case {case}")
t0 = time.perf_counter(); r1 = first(); t_first = time.perf_counter() - t0
t0 = time.perf_counter(); r2 = again(); t_again = time.perf_counter() - t0
print(json.dumps({"import": t_import, "first": t_first, "again": t_again, "cache": str(cache),
                  "result": repr(r2)[:160]}))
"""

CASES = ("tube.state", "tube.limit", "bending.state", "textile.state", "design_file", "design_file.new",
         "cli")


def _env(cache_dir):
    env = dict(os.environ, SOFTJAX_CACHE_DIR=cache_dir, JAX_PLATFORMS=os.environ.get("JAX_PLATFORMS", "cpu"))
    env.pop("SOFTJAX_NO_CACHE", None)  # the cache is what is measured here
    env.pop("JAX_COMPILATION_CACHE_DIR", None)  # (would override SOFTJAX_CACHE_DIR in the library)
    return env


def _cli_command(out):
    exe = Path(sys.executable).parent / "softjax"
    head = [str(exe)] if exe.exists() else [sys.executable, "-m", "softjax.cli"]
    return head + ["design", "designs/index_finger.toml", "--out", out]


def run_case(case, cache_dir, timeout=1800):
    """One fresh subprocess; dict with import / first / again (s), or wall (s) for the CLI."""
    env = _env(cache_dir)
    if case == "cli":
        out = tempfile.mkdtemp(prefix="softjax_latency_out_")
        t0 = time.perf_counter()
        p = subprocess.run(_cli_command(os.path.join(out, "design")), cwd=ROOT, env=env, capture_output=True,
                           text=True, timeout=timeout)
        wall = time.perf_counter() - t0
        shutil.rmtree(out, ignore_errors=True)
        last = (p.stdout.strip().splitlines() or [""])[-1]
        return {"wall": wall, "rc": p.returncode, "result": last[:160]}
    args = [sys.executable, "-c", WORKER, case]
    if case.startswith("design_file"):
        args.append(str(ROOT / "designs" / "index_finger.toml"))
    t0 = time.perf_counter()
    p = subprocess.run(args, cwd=ROOT, env=env, capture_output=True, text=True, timeout=timeout)
    wall = time.perf_counter() - t0
    if p.returncode != 0:
        return {"error": (p.stderr.strip().splitlines() or ["?"])[-1][:200], "wall": wall}
    d = json.loads(p.stdout.strip().splitlines()[-1])
    d["wall"] = wall
    return d


def _s(x):
    return "-" if x is None else (f"{x:.2f}" if x < 10 else f"{x:.1f}")


def latency(cases=CASES, verbose=True):
    """Run every case empty then warm; returns {case: {"empty": dict, "warm": dict}} and prints a table."""
    results = {}
    for case in cases:
        d = tempfile.mkdtemp(prefix="softjax_latency_cache_")
        try:
            results[case] = {"empty": run_case(case, d), "warm": run_case(case, d)}
        finally:
            shutil.rmtree(d, ignore_errors=True)
        if verbose:
            e, w = results[case]["empty"], results[case]["warm"]
            msg = e.get("error") or w.get("error") or e.get("result", "")
            print(f"  {case}: done (empty {e['wall']:.1f} s, warm {w['wall']:.1f} s process wall) {msg[:90]}",
                  file=sys.stderr, flush=True)
    if verbose:
        print_latency(results)
    return results


def print_latency(results):
    print("latency in a fresh process, seconds: empty cache / warm cache (same folder, second fresh process)")
    head = (f"{'function':15s} {'import':>13s} {'first call':>15s} {'repeated call':>15s} "
            f"{'process wall':>15s}")
    print(head)
    print("-" * len(head))
    for case, r in results.items():
        e, w = r["empty"], r["warm"]
        if "error" in e or "error" in w:
            print(f"{case:15s} error: {e.get('error') or w.get('error')}")
            continue
        cols = [f"{_s(e.get(k))} / {_s(w.get(k))}" for k in ("import", "first", "again", "wall")]
        name = "CLI design" if case == "cli" else case
        print(f"{name:15s} {cols[0]:>13s} {cols[1]:>15s} {cols[2]:>15s} {cols[3]:>15s}")
    caches = [r["warm"].get("cache") for r in results.values() if r["warm"].get("cache")]
    if caches:
        c = caches[0]
        where = "OFF" if c == "None" else ("on, a new temp folder per case (SOFTJAX_CACHE_DIR)"
                                           if "softjax_latency_cache_" in c else f"on, {c}")
        print(f"(compilation cache in the workers: {where})")


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cases", nargs="+", choices=CASES, default=list(CASES))
    a = ap.parse_args()
    latency(a.cases)


if __name__ == "__main__":
    main()
