"""Textile benchmark: pressure-controlled ("hoop") textile states on a 50 width x 60 pressure grid.

softjax: one jitted ``vmap`` over widths of :func:`softjax.textile.ramp` (per width: the volume path,
P_crit, then 60 Newton solves warm-started from the path, with stability and admissibility of every
state), timed after compilation (best of 3). The knits lie on the axes (the standard map's layout), so
the untwisted system is solved, ``Options(twist=False)``: the same states as the twisting solve
(tests/test_textile_untwisted.py); ``--twist`` times the twisting 6-unknown solve instead.

Batched NumPy baseline (benchmarks/_numpy_textile.py, issue 24): the same untwisted equations for all
3000 states at once, analytic Jacobian, batched 5 x 5 solves, a coarse pressure march (all widths at
once) and a Hermite predictor, softjax's stopping rule and the same flags (stability, admissibility, the
branch test dP/dV > 0); checked against softjax (psi/L and the ok masks).

Per-state baseline (as careful as the softjax side): the same five equations softjax solves (stationarity of
U - lam V in q = (c, a, b, k), and P_hoop(q) = P; softjax/textile/model.py) in NumPy, vectorised over the
Gauss-Legendre points of both textiles, the gradient of U written by hand (chain rule through the
principal stretches) and the Jacobian of that residual by complex step (all five directions in one
vectorised call; exact to rounding). One damped Newton solve per state, warm-started along the pressures
with a secant predictor (``scipy.optimize.root`` hybr with the same Jacobian as the fallback). No volume
path, P_crit or stability checks: its per-state time is a lower bound. Timed on a subset of widths and
extrapolated per state. The pre-issue-13 baseline (SLSQP at fixed V inside a secant on V) is timed on a
few states for reference (``--old``; always in the full run).

    python benchmarks/textile.py
    python benchmarks/textile.py --quick
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path

import jax
import jax.numpy as jnp
import numpy as np
from scipy import optimize

sys.path.insert(0, str(Path(__file__).resolve().parent))

from _common import best_of, damped_newton, print_table, row  # noqa: E402
from _numpy_textile import BatchedTextile, solve_grid  # noqa: E402

from softjax import textile as tx  # noqa: E402
from softjax.core import defaults  # noqa: E402
from softjax.core.quadrature import reference_rule  # noqa: E402

N_QUAD = tx.Options().n_quad
N_W, N_P = 50, 60
WIDTHS = np.linspace(10.0, 30.0, N_W)
P_KPA = np.linspace(2.0, 85.0, N_P)  # below P_crit of the widest (W = 30 mm: 91.9 kPa)
_H = 1e-30  # complex-step size
_sum = np.add.reduce


# ------------------------------------------------------------------------------ careful baseline
class NumpyTextile:
    """One textile actuator (width W mm), internal units; residual and Jacobian of the "hoop" equations."""

    def __init__(self, params, W, n_quad=N_QUAD):
        X, WQ = reference_rule(n_quad)
        top = np.arange(2 * n_quad) >= n_quad
        self.x = np.concatenate([X, X])
        self.w = np.pi / 2 * np.concatenate([WQ, WQ])
        self.top = top.astype(float)
        self.sgn = np.where(top, -1.0, 1.0)  # ds/dk, s = (2 - k) top, k bottom
        self.C, self.k1, self.k2 = (np.where(top, float(t), float(b))
                                    for t, b in zip(params.top, params.bottom))
        al = np.where(top, float(params.top_alpha), float(params.bottom_alpha))
        self.ca2, self.sa2 = np.cos(al) ** 2, np.sin(al) ** 2
        self.Ri, self.T = W / math.pi, float(params.T)
        self.Csum = float(params.top.C) + float(params.bottom.C)
        Ro = self.Ri + self.T
        self.P_s = (Ro**2 - self.Ri**2) * self.Csum / (2.0 * math.pi * self.Ri**2)
        self.halfpi_x = 0.5 * math.pi * self.x
        self._ih = 1j * _H * np.eye(5)

    def residual_batch(self, Y, P):
        """Residuals (5,) of states Y (n, 5) = (c, a, b, k, lam_hat), real or complex: (n, 5)."""
        c, a, b, k, lh = (Y[:, j:j + 1] for j in range(5))
        top, sgn = self.top, self.sgn
        s = top * 2.0 + sgn * k  # (n, 2nq)
        theta = top * math.pi + s * self.halfpi_x
        dth = sgn * self.halfpi_x  # dtheta/dk
        lt = s * a
        D = 1.0 + a * c
        cth = np.cos(theta)
        lz = b * (1.0 - a * c * cth) / D
        lr = 1.0 / (lt * lz)
        I4m = self.ca2 * lt * lt + self.sa2 * lz * lz - 1.0
        e = self.k1 * I4m * np.exp(self.k2 * I4m * I4m)  # dW/dI4
        lr2 = lr * lr
        W_lt = 2.0 * self.C * (lt - lr2 / lt) + 2.0 * e * self.ca2 * lt
        W_lz = 2.0 * self.C * (lz - lr2 / lz) + 2.0 * e * self.sa2 * lz
        one_c = (1.0 + cth) / (D * D)
        wlz = self.w * W_lz
        wlt = self.w * W_lt
        du = [_sum(wlz * (-a * b * one_c), 1),                     # d/dc
              _sum(wlt * s + wlz * (-b * c * one_c), 1),           # d/da
              _sum(wlz * (lz / b), 1),                             # d/db
              _sum(wlt * (a * sgn) + wlz * (b * a * c * np.sin(theta) * dth / D), 1)]  # d/dk
        a_, b_, c_, D_ = a[:, 0], b[:, 0], c[:, 0], D[:, 0]
        dv = [-a_**3 * b_ / D_**2, a_ * b_ * (2.0 + a_ * c_) / D_**2, a_ * a_ / D_, 0.0]
        sig = 2.0 * self.C * (lt * lt - lr2) + 2.0 * e * self.ca2 * lt * lt
        ph = _sum(self.w * sig * np.log1p(lr * self.T / (a * self.Ri)), 1) / (2.0 * math.pi)
        lh_ = lh[:, 0]
        return np.stack([du[j] / self.Csum - lh_ * dv[j] for j in range(4)] + [(ph - P) / self.P_s], 1)

    def residual(self, y, P):
        return self.residual_batch(np.asarray(y, float)[None], P)[0]

    def value_and_jacobian(self, y, P):
        Z = self.residual_batch(np.asarray(y, float)[None] + self._ih, P)  # (dir, eq)
        return Z[0].real, Z.imag.T * (1.0 / _H)

    def solve(self, P, y0, tol=1e-10, max_iter=60):
        """Damped Newton (softjax's stopping rule: ||r|| <= tol, then one polishing step)."""
        y, ok = damped_newton(lambda x: self.value_and_jacobian(x, P), lambda x: self.residual(x, P),
                              np.asarray(y0, float), np.linalg.solve, tol, max_iter)
        if ok:
            return y, True
        sol = optimize.root(self.residual, np.asarray(y0, float), args=(P,), method="hybr",
                            jac=lambda y_, P_: self.value_and_jacobian(y_, P_)[1], options={"xtol": 1e-12})
        return sol.x, bool(sol.success) and float(np.linalg.norm(sol.fun)) < 1e-9

    def psi_per_L(self, y):
        c, a, b = y[0], y[1], y[2]
        return b * c / (self.Ri * (1.0 + a * c))


def newton_ramp(model: NumpyTextile, pressures_mpa):
    """psi/L (rad/mm) along ascending pressures, warm-started by a secant predictor."""
    y1 = y2 = np.array([0.0, 1.0, 1.0, 1.0, 0.0])  # the reference state (c, a, b, k, lam_hat)
    s1 = s2 = 0.0
    n_ok = 0
    out, oks = np.empty(len(pressures_mpa)), np.zeros(len(pressures_mpa), bool)
    for i, P in enumerate(pressures_mpa):
        guess = y1 + (y1 - y2) * ((P - s1) / (s1 - s2)) if n_ok >= 2 else y1
        y, ok = model.solve(P, guess)
        if not ok and n_ok >= 2:
            y, ok = model.solve(P, y1)
        if ok:
            y1, s1, y2, s2, n_ok = y, P, y1, s1, n_ok + 1
        out[i], oks[i] = model.psi_per_L(y), ok
    return out, oks


# ------------------------------------------------------------------ the pre-issue-13 baseline
X, WQ = reference_rule(N_QUAD)
XX, WW = np.concatenate([X, X]), np.pi / 2 * np.concatenate([WQ, WQ])
TOP = np.arange(2 * N_QUAD) >= N_QUAD
_BASE = tx.make_params()
C_, K1, K2 = (np.where(TOP, float(t), float(b)) for t, b in zip(_BASE.top, _BASE.bottom))
CIRC = np.where(TOP, 1.0, 0.0)


def np_stretches(q):
    c, a, b, k = q
    theta = np.where(TOP, np.pi + (2 - k) * np.pi / 2 * XX, k * np.pi / 2 * XX)
    lt = np.where(TOP, 2 - k, k) * a
    lz = b * (1 - a * c * np.cos(theta)) / (1 + a * c)
    return 1 / (lt * lz), lt, lz


def np_u(q):
    lr, lt, lz = np_stretches(q)
    I4 = CIRC * lt**2 + (1 - CIRC) * lz**2
    W = C_ * (lr**2 + lt**2 + lz**2 - 3) + K1 / (2 * K2) * np.expm1(K2 * (I4 - 1) ** 2)
    return np.sum(WW * W)


def np_v(q):
    c, a, b, _ = q
    return a * a * b / (1 + a * c)


def np_hoop(q, Ri, T):
    lr, lt, lz = np_stretches(q)
    I4 = CIRC * lt**2 + (1 - CIRC) * lz**2
    W4 = K1 * (I4 - 1) * np.exp(K2 * (I4 - 1) ** 2)
    sig = 2 * C_ * (lt**2 - lr**2) + 2 * W4 * CIRC * lt**2
    return np.sum(WW * sig * np.log1p(lr * T / (q[1] * Ri))) / (2 * np.pi)


def slsqp_states(W, pressures_mpa, T=defaults.TEXTILE_THICKNESS_MM):
    """The old baseline: psi/L at each pressure for one width (SLSQP at fixed V, secant on V)."""
    Ri = W / np.pi
    q = np.array([0.0, 1.0, 1.0, 1.0])
    v_prev, out = 1.0, []

    def q_of_v(v, q0):
        cons = [{"type": "eq", "fun": lambda x: np_v(x) - v}]
        r = optimize.minimize(np_u, q0, method="SLSQP", constraints=cons,
                              options={"ftol": 1e-14, "maxiter": 200})
        return r.x

    for P in pressures_mpa:
        cache = {}

        def f(v, q0=q, cache=cache, P=P):
            cache[v] = q_of_v(v, q0)
            return np_hoop(cache[v], Ri, T) - P

        sol = optimize.root_scalar(f, x0=v_prev, x1=v_prev * 1.02 + 0.01, method="secant", xtol=1e-12)
        v_prev = sol.root
        q = cache.get(sol.root, q_of_v(sol.root, q))
        c, a, b, _ = q
        out.append(b * c / (Ri * (1 + a * c)))
    return np.array(out)


# ------------------------------------------------------------------------------------------ row
def textile_row(quick=False, old=None, verbose=True, twist=False):
    """50 x 60 hoop states: softjax ramp grid vs the batched NumPy baseline (and the per-state Newton
    one). ``twist``: softjax solves the twisting 6-unknown system (else the untwisted one, the same states
    for these knits). Returns a row dict."""
    old = (not quick) if old is None else old
    base = tx.make_params()
    params = base._replace(W=jnp.asarray(WIDTHS))
    axes = jax.tree_util.tree_map(lambda _: None, base)._replace(W=0)
    opts = tx.Options(definition="hoop", twist=twist)
    sweep = jax.jit(jax.vmap(lambda p, P: tx.ramp(p, P, opts=opts)[0], in_axes=(axes, None)))
    P = jnp.asarray(P_KPA / 1000.0)
    t0 = time.perf_counter()
    jax.block_until_ready(sweep(params, P))
    t_first = time.perf_counter() - t0
    t_grid, s = best_of(lambda: jax.block_until_ready(sweep(params, P)), 2 if quick else 3)
    ok = np.asarray(s.ok)
    psi = np.asarray(s.psi_per_L)

    bt = BatchedTextile(base, N_QUAD, "hoop")  # constants built outside the timing
    t_np, g = best_of(lambda: solve_grid(bt, WIDTHS, P_KPA / 1000.0), 3)
    np_us = 1e6 * t_np / (N_W * N_P)
    np_diff = float(np.max(np.abs(g["psi_per_L"] - psi)))
    y_sj = np.delete(np.asarray(s.y), 4, axis=-1)
    np_ydiff = float(np.max(np.abs(g["y"] - y_sj) / np.maximum(np.abs(y_sj), 1.0)))
    np_masks = all(np.array_equal(g[f], np.asarray(getattr(s, f))) for f in ("ok", "converged", "stable",
                                                                              "admissible"))

    sub_w = [0, 49] if quick else [0, 12, 24, 36, 49]
    t_b, diff, n_b, n_fail = 0.0, 0.0, 0, 0
    for i in sub_w:
        m = NumpyTextile(base, WIDTHS[i])  # per-width constants built outside the timing
        dt, (ref, oks) = best_of(lambda m=m: newton_ramp(m, P_KPA / 1000.0), 2)
        t_b += dt
        n_b += N_P
        n_fail += int((~oks).sum())
        both = oks & ok[i]
        diff = max(diff, float(np.max(np.abs(ref[both] - psi[i][both]))))
    base_us = 1e6 * t_b / n_b
    old_us = None
    if old:
        sub_p = [5, 40]
        t0 = time.perf_counter()
        for i in (0, 49):
            slsqp_states(WIDTHS[i], P_KPA[sub_p] / 1000.0)
        old_us = 1e6 * (time.perf_counter() - t0) / (2 * len(sub_p))
    same = "same flags" if np_masks else "flags DIFFER"
    note = (f"batched NumPy (analytic J, march + Hermite predictor, {same}); "
            f"per-state Newton {base_us:.0f} us ({n_b} states)"
            + (f"; old SLSQP+secant {old_us / 1e3:.0f} ms/state" if old_us else "")
            + ("; softjax twisting solve" if twist else ""))
    r = row(f"textile {N_W}x{N_P} (hoop)", t_grid, N_W * N_P, np_us, max(np_diff, diff), note,
            first_s=t_first, old_us=old_us, ok=int(ok.sum()), baseline_failures=n_fail, newton_us=base_us,
            numpy_ok=int(g["ok"].sum()), numpy_masks_equal=np_masks, numpy_y_diff=np_ydiff)
    if verbose:
        print(f"textile: {N_W} widths x {N_P} pressures ({'twisting' if twist else 'untwisted'} solve), ok "
              f"{ok.sum()}/{ok.size}; compile+first {t_first:.1f} s, timed {t_grid:.3f} s "
              f"({r['sj_us']:.1f} us/state)")
        print(f"  batched NumPy {np_us:.0f} us/state (all {N_W * N_P} states, ok {int(g['ok'].sum())}, masks "
              f"{'equal' if np_masks else 'DIFFER'}; max |psi/L diff| {np.degrees(np_diff):.1e} deg/mm, "
              f"max |y diff| {np_ydiff:.1e})")
        print(f"  per-state Newton {base_us:.0f} us ({n_b} states, {n_fail} not converged)"
              + (f", old SLSQP+secant {old_us:.0f} us" if old_us else "")
              + f"; max |psi/L diff| {np.degrees(diff):.1e} deg/mm")
    return r


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="2 widths for the baseline, no old baseline")
    ap.add_argument("--old", action="store_true", help="also time the old SLSQP baseline (a few states)")
    ap.add_argument("--twist", action="store_true", help="softjax solves the twisting 6-unknown system")
    a = ap.parse_args()
    r = textile_row(a.quick, old=True if a.old else None, twist=a.twist)
    print()
    print_table([r])


if __name__ == "__main__":
    main()
