"""Automatic layouts: the number of candidates, the time per candidate designed in the search's batches
against one at a time through the per-layout path, and the total time of the index finger's search with
a budget of 8 segments (softjax/actuator/layout/search.py).

* candidates: enumerated (structures x material choices), pruned by the exact lower bounds, fitted
  (screened), designed (multi-start);
* batched: the search's fitting time (screening + design stages, compilation of the one template
  included, and again with the template already compiled) divided by the candidates it fitted;
* one at a time: ``--one-at-a-time K`` candidates of the same search, each through the existing
  per-layout path (its own Problem, its own compiled residual Jacobian, ``levenberg_marquardt`` from the
  source's initial guess with the search's screening iterations, then the design-stage iterations from
  the same starts): per candidate with its compilation and after it;
* total: the whole search, wall time (compilation included; ``SOFTJAX_NO_CACHE=1`` unless set, so no
  compiled program is loaded from disk).

    python benchmarks/layouts.py                      # index finger, budget 8, 2 layouts one at a time
    python benchmarks/layouts.py --max-segments 7 --one-at-a-time 1
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
sys.path.insert(0, str(HERE))
sys.path.insert(1, str(ROOT))

import _common  # noqa: E402,F401  (SOFTJAX_NO_CACHE=1 before softjax is imported)


def one_at_a_time(df, models, cand, screen_iter, max_iter, starts, seed):
    """One candidate through its own Problem and compiled program, the search's two stages:
    (compile s, screening s, design s), the stages timed after compilation."""
    import jax
    import jax.numpy as jnp

    from softjax.actuator.layout.search import candidate_problem
    from softjax.actuator.optimise import ResidualJacobian, levenberg_marquardt
    from softjax.core.transforms import random_starts

    pb = candidate_problem(df, cand, models)
    u0 = pb.u_from_x(pb.x0_source())
    U0 = np.vstack([u0, random_starts(pb.variables, max(starts - 1, 0), seed)])
    t = time.perf_counter()
    fun = ResidualJacobian(pb)  # a fresh compilation, as every new layout needs
    jax.block_until_ready(fun(jnp.asarray(u0[None])))
    jax.block_until_ready(fun(jnp.asarray(U0)))
    t_compile = time.perf_counter() - t
    t = time.perf_counter()
    r1 = levenberg_marquardt(pb, u0[None], max_iter=screen_iter, verbose=None, fun=fun)
    t_screen = time.perf_counter() - t
    U0[0] = r1.u[0]
    t = time.perf_counter()
    levenberg_marquardt(pb, U0, max_iter=max_iter, verbose=None, fun=fun)
    return t_compile, t_screen, time.perf_counter() - t


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--file", default=str(ROOT / "designs" / "index_finger.toml"))
    ap.add_argument("--max-segments", type=int, default=8)
    ap.add_argument("--one-at-a-time", type=int, default=2, help="candidates designed one at a time")
    a = ap.parse_args(argv)

    from softjax.actuator import designfile
    from softjax.actuator.layout.search import search
    from softjax.actuator.segments import ElastomerModels

    df = designfile.load(a.file)
    models = ElastomerModels(df.actuator.materials)
    kw = dict(starts=3, max_iter=60, screen_iter=12, seed=0)
    t0 = time.perf_counter()
    res = search(df, models, max_segments=a.max_segments, verbose=print, **kw)
    total = time.perf_counter() - t0
    t1 = time.perf_counter()
    warm = search(df, models, max_segments=a.max_segments, verbose=None, **kw)  # template compiled already
    total_warm = time.perf_counter() - t1
    c = res.candidates
    fitted = [x for x in c if x.objective is not None]
    designed = [x for x in c if x.stage == "designed"]
    fit_s = res.timings["screen_s"] + res.timings["design_s"]
    print()
    print(f"layout search: {a.file}, at most {a.max_segments} segments, starts {kw['starts']}, screening "
          f"{kw['screen_iter']} iterations, design {kw['max_iter']} iterations")
    print(f"  candidates: {len(c)} enumerated ({res.n_structures} structures x "
          f"{len(c) // max(res.n_structures, 1)} material choices), {len(c) - len(fitted)} pruned by lower "
          f"bounds, {len(fitted)} screened, {len(designed)} designed; {res.rows_evaluated} row evaluations")
    print(f"  chosen: {res.best.layout.code()}  objective {res.best.objective:.4e} ({res.best.status}); "
          f"warm rerun chose {warm.best.layout.code()}")
    k = min(a.one_at_a_time, len(designed))
    sample = designed[:k]
    singles = [one_at_a_time(df, models, s, kw["screen_iter"], kw["max_iter"], kw["starts"], kw["seed"])
               for s in sample]
    n_scr, n_des = len(fitted), max(len(designed), 1)
    comp = np.mean([x[0] for x in singles]) if singles else float("nan")
    scr = np.mean([x[1] for x in singles]) if singles else float("nan")
    des = np.mean([x[2] for x in singles]) if singles else float("nan")
    print()
    print(f"{'time per candidate (s / candidate)':52s} {'batched (search)':>17s} {'one at a time':>14s}")
    print(f"{'  screening stage, compiled already':52s} {warm.timings['screen_s'] / n_scr:17.3f} {scr:14.3f}")
    print(f"{'  design stage, compiled already':52s} {warm.timings['design_s'] / n_des:17.3f} {des:14.3f}")
    print(f"{'  compilation (per template / per layout)':52s} {'':17s} {comp:14.3f}")
    print(f"{'  all stages with compilation, per fitted candidate':52s} {fit_s / n_scr:17.3f} "
          f"{comp + scr + des * len(designed) / n_scr:14.3f}")
    print(f"  (one at a time: {len(singles)} of the designed candidates, each with its own Problem and "
          f"compiled program; batched: the search's stage times over its {n_scr} screened and "
          f"{len(designed)} designed candidates)")
    print()
    print(f"total time of the search: {total:.1f} s (compilation included); with the template compiled: "
          f"{total_warm:.1f} s")
    if singles:
        est = n_scr * (comp + scr) + len(designed) * des
        print(f"the same candidates one at a time: about {est:.0f} s with compilation "
              f"({n_scr * scr + len(designed) * des:.0f} s without)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
