"""Index-finger design: softjax (exact implicit gradients, trust-region LM, jitted) vs SciPy
``least_squares`` with finite-difference Jacobians on the same objective, and the cost of softjax's
gradient relative to one forward evaluation.

Rows of ``benchmarks/run_all.py`` (:func:`design_rows`):

* optimisation wall time: softjax ``levenberg_marquardt`` from the source's initial guess, timed on a
  second run (after compilation), and the first run including building and compiling the residual /
  Jacobian program; SciPy ``least_squares(method="trf", jac="2-point")`` on a NumPy port of the same
  residuals (links mm, bends deg; same variables, transforms and targets). The port is as careful as the
  per-model baselines: tube segments by benchmarks/_numpy_tube.py (vectorised quadrature, Newton with the
  exact Jacobian), bending segments by benchmarks/bending.py's NumpyBend (Newton with the analytic
  slope), each solve warm-started from the same segment's previous solution (which is what finite
  differences make cheap); no limit-pressure searches (softjax does one per tube segment per evaluation).
* gradient / forward: ``jit(problem.residuals_of_x)`` at the initial guess vs the Jacobian softjax's
  optimiser uses (``residual_jacobian(problem).of_x``: jitted, vmapped ``jax.jacfwd``), both after
  compilation (target <= 3).

    python benchmarks/design.py            # one start (the source's guess), both to convergence
    python benchmarks/design.py --quick    # the same, fewer repeats of the gradient timing
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path

import numpy as np
import scipy.optimize as so

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
sys.path.insert(0, str(HERE))
sys.path.insert(1, str(ROOT))

import _numpy_tube as npt  # noqa: E402
from _common import print_table, row  # noqa: E402


# ------------------------------------------------------------------ NumPy port of the objective
class ObjectivePort:
    """The "links" residuals of softjax.actuator.problem for one Problem, in NumPy, warm-started solves."""

    def __init__(self, pb):
        from bending import NumpyBend

        from softjax.actuator.chain import link_matrix

        self.pb, self.act = pb, pb.actuator
        self.A = link_matrix(self.act)
        m = pb.models  # softjax.actuator.segments.ElastomerModels: the same parameters as softjax uses
        self.tube2 = npt.NumpyTube.of(m.tube_params)
        self.tube1 = npt.NumpyTube.of(m.twist_params)
        self.bend = NumpyBend(m.bend_params, 0.1)
        self.Ri, self.cb = float(m.Ri), math.cos(float(m.phi_bar))
        self.warm = {}  # (segment, configuration) -> last solution
        self.nfev = self.n_solves = 0

    def x_of_u(self, u):
        x = []
        for v, ui in zip(self.pb.variables, u):
            s = 0.5 * (1 + math.sin(ui))
            x.append(
                v.lo + (v.hi - v.lo) * s
                if v.transform == "sine"
                else math.exp(math.log(v.lo) + (math.log(v.hi) - math.log(v.lo)) * s)
            )
        return np.array(x)

    def _tube(self, i, c, kind, alpha, p):
        t = self.tube1.with_alpha([alpha]) if kind == "twisting" else self.tube2.with_alpha([alpha, -alpha])
        y0 = self.warm.get((i, c))
        y, ok = (False, False) if y0 is None else t.solve_newton(p, y0)
        if y0 is None or not ok:
            y, ok = t.solve_newton(p)
        self.warm[(i, c)] = y
        self.n_solves += 1
        return y

    def _bending(self, i, c, alpha, p):
        k = self.bend.with_alpha(alpha).solve(p, self.warm.get((i, c)))
        self.warm[(i, c)] = k
        self.n_solves += 1
        return k

    def residuals(self, u):
        self.nfev += 1
        pb, act = self.pb, self.act
        x = self.x_of_u(u)
        n = len(act.kinds)
        alpha, l0, P = np.zeros(n), np.zeros(n), []
        for v, xv in zip(pb.variables, x):
            if v.kind == "alpha":
                alpha[v.segment] = xv
            elif v.kind == "length":
                l0[v.segment] = xv
            else:
                P.append(xv)
        N = len(P)
        lam, kap = np.ones((N, n)), np.zeros((N, n))
        for c, p in enumerate(P):
            for i, k in enumerate(act.kinds):
                if k == "bending":
                    kap[c, i] = self._bending(i, c, alpha[i], p)
                else:
                    lam[c, i] = self._tube(i, c, k, alpha[i], p)[0]
        bend = np.array([k == "bending" for k in act.kinds])
        ell_fixed = np.where(bend, l0 + self.Ri * kap * l0 * (self.cb + 1.0), 0.0)
        Lt = np.asarray(pb.targets.links_mm)
        for kk in range(self.A.shape[0]):
            E = [i for i in range(n) if self.A[kk, i] == 1.0 and not bend[i]]
            if E:
                b = Lt[:, kk] - ell_fixed @ self.A[kk]
                M = lam[:, E]
                G = M.T @ M
                G = G + pb.ridge * (np.trace(G) + 1.0) * np.eye(len(E))
                l0[E] = np.maximum(np.linalg.solve(G, M.T @ b), 1.0)
        ell = np.where(bend, ell_fixed, lam * l0)
        links = ell @ self.A.T
        bends = np.rad2deg(kap * l0)[:, list(act.joints)]
        return np.concatenate([links - Lt, bends - np.asarray(pb.targets.bends_deg)], axis=1).ravel()


def _problem():
    from softjax.actuator import designfile
    from softjax.actuator.segments import ElastomerModels

    df = designfile.load(ROOT / "designs" / "index_finger.toml")
    pb = df.problem(ElastomerModels(df.actuator.materials))
    return pb, pb.u_from_x(pb.x0_source())


# ------------------------------------------------------------------------------ gradient / forward
def gradient_row(pb=None, repeat=20, verbose=True):
    """Time of the optimiser's Jacobian (jitted vmapped jacfwd, one point) over one jitted forward
    residual evaluation at the initial guess, both after compilation. Returns a row dict."""
    import jax
    import jax.numpy as jnp

    from softjax.actuator.optimise import residual_jacobian

    if pb is None:
        pb, _ = _problem()
    x0 = jnp.asarray(pb.x0_source())
    fwd = jax.jit(pb.residuals_of_x)
    jac = residual_jacobian(pb)
    X = x0[None]
    t0 = time.perf_counter()
    r = jax.block_until_ready(fwd(x0))
    t_cf = time.perf_counter() - t0
    t0 = time.perf_counter()
    J, r2 = jax.block_until_ready(jac.of_x(X))
    t_cj = time.perf_counter() - t0

    def best(f):
        ts = []
        for _ in range(repeat):
            t = time.perf_counter()
            jax.block_until_ready(f())
            ts.append(time.perf_counter() - t)
        return min(ts)

    t_f = best(lambda: fwd(x0))
    t_j = best(lambda: jac.of_x(X))
    ratio = t_j / t_f
    d = float(np.max(np.abs(np.asarray(r) - np.asarray(r2)[0])))
    out = row("design gradient / forward", t_j, 1, 1e6 * t_f, d,
              f"columns: Jacobian {J.shape[1]}x{J.shape[2]} (jacfwd) | residuals; ratio = J/r, target <= 3",
              compile_forward_s=t_cf, compile_jacobian_s=t_cj)
    out["ratio"] = ratio
    if verbose:
        print(f"design gradient: forward {1e3 * t_f:.2f} ms (compile {t_cf:.1f} s), Jacobian "
              f"{1e3 * t_j:.2f} ms (compile {t_cj:.1f} s): gradient / forward = {ratio:.2f} (target <= 3); "
              f"max |r_fwd - r_jac| {d:.1e}")
    return out


# ------------------------------------------------------------------------------ optimisation
def design_rows(quick=False, verbose=True):
    """[optimisation row, incl.-compile row, gradient row] (dicts, see benchmarks/_common.py)."""
    import jax.numpy as jnp

    from softjax.actuator.optimise import levenberg_marquardt, residual_jacobian

    max_iter, max_nfev = 100, 3000  # both run to convergence (quick only repeats the timings less)
    pb, u0 = _problem()
    n_var = u0.size

    t0 = time.perf_counter()
    fun = residual_jacobian(pb)
    res1 = levenberg_marquardt(pb, u0[None], max_iter=max_iter, verbose=None, fun=fun)
    t_first = time.perf_counter() - t0
    t0 = time.perf_counter()
    res = levenberg_marquardt(pb, u0[None], max_iter=max_iter, verbose=None, fun=fun)
    t_sj = time.perf_counter() - t0
    f_sj = float(res.value[0])
    assert abs(float(res1.value[0]) - f_sj) <= 1e-9 * max(1.0, f_sj)

    port = ObjectivePort(pb)
    r_np = port.residuals(u0)
    _, r_jax = fun(jnp.asarray(u0[None]))
    consistency = float(np.max(np.abs(r_np - np.asarray(r_jax)[0])))
    port.nfev = port.n_solves = 0
    port.warm.clear()
    t0 = time.perf_counter()
    sp = so.least_squares(port.residuals, u0, method="trf", jac="2-point", xtol=1e-10, ftol=1e-10, gtol=1e-10,
                          max_nfev=max_nfev)
    t_sp = time.perf_counter() - t0
    f_sp = float(np.sum(sp.fun**2))
    rows = [
        row("design optimisation (index finger)", t_sj, 1, 1e6 * t_sp, None,
            f"whole run; softjax {res.iterations} LM its, {res.evaluations} r+J, f {f_sj:.3e}; SciPy "
            f"{port.nfev} evals ({sp.njev} FD J), f {f_sp:.3e}", f_softjax=f_sj, f_scipy=f_sp),
        row("design incl. compile", t_first, 1, 1e6 * t_sp, None,
            "softjax first run: build + compile + optimise"),
    ]
    if verbose:
        print(f"design (index finger, {n_var} variables, {pb.targets.n} configurations): port vs softjax "
              f"residuals at the guess max |diff| {consistency:.1e}")
        print(f"  softjax LM: {t_sj:.2f} s after compile, {t_first:.1f} s first run incl. compile; "
              f"{res.evaluations} evaluations, objective {f_sj:.6e}, status {res.status[0]}")
        print(f"  SciPy least_squares (trf, 2-point FD): {t_sp:.2f} s, {port.nfev} residual evaluations "
              f"incl. FD ({port.n_solves} segment solves), objective {f_sp:.6e}, status {sp.status}")
    rows[0]["consistency"] = consistency
    rows.append(gradient_row(pb, repeat=10 if quick else 30, verbose=verbose))
    return rows


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="fewer repeats of the gradient timing")
    a = ap.parse_args()
    rows = design_rows(a.quick)
    print()
    print_table(rows)


if __name__ == "__main__":
    main()
