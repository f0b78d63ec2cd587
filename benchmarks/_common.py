"""Helpers shared by the benchmarks: timing, the row dictionary every benchmark returns, the table.

Not a benchmark itself. A *row* is a dict with the keys

    row            short name
    sj_s           softjax wall time of the timed (compiled) call, s
    states         states in that call
    sj_us          softjax per state, us
    base_us        baseline per state, us (its own measured time)
    ratio          base_us / sj_us
    max_diff       max |softjax - baseline| over the compared states (None where not meaningful)
    note           what the baseline is / what was extrapolated

and any further numbers (compile times, ...) a benchmark wants to print.

Importing this module (the benchmarks do, before softjax) sets ``SOFTJAX_NO_CACHE=1`` unless the
variable is already set: compile times printed by the benchmarks are real compilations, not loads from
softjax's persistent compilation cache (run with ``SOFTJAX_NO_CACHE=0`` to allow the cache;
benchmarks/latency.py measures the cache explicitly).
"""

from __future__ import annotations

import math
import os
import time

os.environ.setdefault("SOFTJAX_NO_CACHE", "1")


def best_of(fn, repeat=3):
    """(min wall time over ``repeat`` calls of ``fn()``, last result). Block inside ``fn``."""
    best, out = float("inf"), None
    for _ in range(max(1, repeat)):
        t0 = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t0)
    return best, out


def row(name, sj_s, states, base_us, max_diff=None, note="", **extra):
    """A row dict (see the module docstring); ``sj_s`` for ``states`` states."""
    sj_us = 1e6 * sj_s / states
    d = {"row": name, "sj_s": sj_s, "states": states, "sj_us": sj_us, "base_us": base_us,
         "ratio": base_us / sj_us if sj_us > 0 else float("nan"), "max_diff": max_diff, "note": note}
    d.update(extra)
    return d


def fmt_us(us):
    if us is None:
        return "-"
    if us >= 1e6:
        return f"{us / 1e6:.2f} s"
    if us >= 1e4:
        return f"{us / 1e3:.1f} ms"
    return f"{us:.1f} us" if us < 100 else f"{us:.0f} us"


def print_table(rows, file=None):
    """One table: row | softjax per state | baseline per state | ratio | max|diff| | note."""
    head = f"{'row':34s} {'softjax/state':>14s} {'baseline/state':>15s} {'ratio':>8s} {'max|diff|':>9s}  note"
    print(head, file=file)
    print("-" * len(head), file=file)
    for r in rows:
        md = r.get("max_diff")
        mds = "-" if md is None else f"{md:.1e}"
        ratio = r.get("ratio")
        rs = "-" if ratio is None else f"{ratio:.1f}x"
        print(f"{r['row']:34s} {fmt_us(r.get('sj_us')):>14s} {fmt_us(r.get('base_us')):>15s} {rs:>8s} "
              f"{mds:>9s}  {r.get('note', '')}", file=file, flush=True)


def machine_line():
    """Device, CPU count, load average and whether softjax's persistent cache is on (import softjax first)."""
    import jax

    try:
        load = "load average " + " ".join(f"{x:.2f}" for x in os.getloadavg())
    except OSError:
        load = ""
    cache = os.environ.get("SOFTJAX_NO_CACHE", "")
    cache_txt = "persistent compilation cache off" if cache.strip().lower() in ("1", "true", "yes", "on") \
        else "persistent compilation cache on"
    return (f"device {jax.devices()[0].platform} ({jax.devices()[0].device_kind}), {os.cpu_count()} CPUs, "
            f"{load}, {cache_txt}, jax {jax.__version__}")


def damped_newton(value_and_jacobian, residual, y0, solve, tol=1e-10, max_iter=60):
    """The baselines' damped Newton, with softjax.core.solver's stopping rule: full step halved (up to
    12 times) until ``||r||`` decreases (Armijo, 1e-4), stop at ``||r|| <= tol``, then one polishing
    step kept only if it lowers ``||r||``.

    ``value_and_jacobian(y) -> (r, J)``, ``residual(y) -> r``, ``solve(J, b) -> x`` with ``J x = b``.
    Returns (y, converged).
    """
    y = y0
    r, J = value_and_jacobian(y)
    rn = math.sqrt(r @ r)
    it = 0
    while rn > tol and it < max_iter and math.isfinite(rn):
        dy = -solve(J, r)
        t = 1.0
        for _ in range(12):
            y_t = y + t * dy
            r_t, J_t = value_and_jacobian(y_t)
            rn_t = math.sqrt(r_t @ r_t)
            if rn_t <= (1.0 - 1e-4 * t) * rn:
                break
            t *= 0.5
        y, r, J, rn, it = y_t, r_t, J_t, rn_t, it + 1
    if rn <= tol and it > 0:  # polish
        y_t = y - solve(J, r)
        r_t = residual(y_t)
        rn_t = math.sqrt(r_t @ r_t)
        if rn_t < rn:
            y, rn = y_t, rn_t
    return y, rn <= tol
