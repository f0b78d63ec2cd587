"""Textile benchmark: pressure-controlled ("hoop") textile states on a 50 width x 60 pressure grid.

softjax: one jitted ``vmap`` over widths of :func:`softjax.textile.ramp` (per width: the volume path,
P_crit, then 60 Newton solves warm-started from the path, with stability and admissibility of every
state), timed after compilation (best of 3). The knits lie on the axes (the standard map's layout), so
the untwisted system is solved, ``Options(twist=False)``: the same states as the twisting solve
(tests/test_textile_untwisted.py); ``--twist`` times the twisting 6-unknown solve instead.

Batched NumPy baseline (benchmarks/_numpy_textile.py ``solve_grid``, issue 24): the same work for all
widths at once, in the same untwisted equations with their analytic Jacobian and batched 5 x 5 solves --
the volume path at softjax's samples (``Options().v_path``, quadratic predictor from the tangent, each
width until its first decrease of the pressure), P_crit per width (the first sampled decrease, then the
root of dP/dv from cubic Hermite / secant steps to softjax's XTOL), then every pressure state from the
cubic Hermite of the path in v and one batched Newton, flagged as softjax's ``_solve_on_branch`` (above
P_crit or past the limit's volume: not ok, the limit state reported). Checked against softjax: P_crit
and its volume per width, psi/L and y, and the ok / converged / stable / admissible masks, on the
benchmark grid (every pressure below P_crit of the widest actuator) and on a 0-300 kPa grid of the same
size (the standard textile map's range, above P_crit of most widths: there the limit decides the masks),
timed on both. The earlier NumPy baseline (``solve_grid_march``: a pressure march + Hermite fill with the
local test dP/dV > 0, no volume path or P_crit) is timed beside it on the benchmark grid for reference.

Per-state baseline (as careful as the softjax side): the same five equations softjax solves (stationarity of
U - lam V in q = (c, a, b, k), and P_hoop(q) = P; softjax/textile/model.py) in NumPy, vectorised over the
Gauss-Legendre points of both textiles, the gradient of U written by hand (chain rule through the
principal stretches) and the Jacobian of that residual by complex step (all five directions in one
vectorised call; exact to rounding). One damped Newton solve per state, warm-started along the pressures
with a secant predictor (``scipy.optimize.root`` hybr with the same Jacobian as the fallback). No volume
path, P_crit or stability checks: its per-state time is a lower bound. Timed on a subset of widths and
extrapolated per state. The pre-issue-13 baseline (SLSQP at fixed V inside a secant on V) is timed on a
few states for reference (``--old``; always in the full run).

Every timing line carries the load average (the machine may be shared).

    python benchmarks/textile.py
    python benchmarks/textile.py --quick
"""

from __future__ import annotations

import argparse
import math
import os
import sys
import time
from pathlib import Path

import jax
import jax.numpy as jnp
import numpy as np
from scipy import optimize

sys.path.insert(0, str(Path(__file__).resolve().parent))

from _common import best_of, damped_newton, print_table, row  # noqa: E402
from _numpy_textile import BatchedTextile, solve_grid, solve_grid_march  # noqa: E402

from softjax import textile as tx  # noqa: E402
from softjax.core import defaults  # noqa: E402
from softjax.core.quadrature import reference_rule  # noqa: E402

N_QUAD = tx.Options().n_quad
N_W, N_P = 50, 60
WIDTHS = np.linspace(10.0, 30.0, N_W)
P_KPA = np.linspace(2.0, 85.0, N_P)  # below P_crit of the widest (W = 30 mm: 91.9 kPa)
P_WIDE_KPA = np.linspace(0.0, 300.0, N_P)  # the standard textile map's range (softjax.maps.textile_map:
# 0..300 kPa), above P_crit of most widths (91.9 kPa at 30 mm .. 271.7 kPa at 10 mm); N_P points so that
# softjax's compiled program is reused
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


def _load_avg():
    try:
        return "load average " + " ".join(f"{x:.2f}" for x in os.getloadavg())
    except OSError:
        return "load average n/a"


def compare(g, s, lp):
    """The batched NumPy grid ``g`` (:func:`_numpy_textile.solve_grid`) against softjax's states ``s`` and
    limit points ``lp`` (batched over widths): a dict of max |P_crit| relative and |v_crit| differences,
    max |psi/L| difference on the cells ok for both, max relative |y| difference on every cell, whether
    the found flags and the ok / converged / stable / admissible masks are equal, and the ok count."""
    ok = np.asarray(s.ok)
    pc = np.asarray(lp.load)
    both = ok & g["ok"]
    y_sj = np.delete(np.asarray(s.y), 4, axis=-1)
    masks = all(np.array_equal(g[f], np.asarray(getattr(s, f)))
                for f in ("ok", "converged", "stable", "admissible"))
    return dict(pcrit_rel=float(np.max(np.abs(g["p_crit"] / pc - 1.0))),
                vcrit=float(np.max(np.abs(g["v_crit"] - np.asarray(lp.control)))),
                found=bool(np.array_equal(g["found"], np.asarray(lp.found))),
                psi=float(np.max(np.abs(g["psi_per_L"] - np.asarray(s.psi_per_L))[both], initial=0.0)),
                y=float(np.max(np.abs(g["y"] - y_sj) / np.maximum(np.abs(y_sj), 1.0))),
                masks=masks, ok=int(ok.sum()), numpy_ok=int(g["ok"].sum()))


def _check_line(c):
    return (f"P_crit max rel diff {c['pcrit_rel']:.1e} (v_crit {c['vcrit']:.1e}, found "
            f"{'equal' if c['found'] else 'DIFFER'}), masks {'equal' if c['masks'] else 'DIFFER'} (ok "
            f"{c['numpy_ok']} vs {c['ok']}), max |psi/L diff| on ok {np.degrees(c['psi']):.1e} deg/mm, "
            f"max |y diff| {c['y']:.1e}")


# ------------------------------------------------------------------------------------------ row
def textile_row(quick=False, old=None, verbose=True, twist=False):
    """50 x 60 hoop states: softjax ramp grid vs the batched NumPy baseline doing the same work (and the
    earlier pressure-march NumPy baseline, the per-state Newton one); both checked on the benchmark grid
    and on the 0-300 kPa grid. ``twist``: softjax solves the twisting 6-unknown system (else the untwisted
    one, the same states for these knits). Returns a row dict."""
    old = (not quick) if old is None else old
    base = tx.make_params()
    params = base._replace(W=jnp.asarray(WIDTHS))
    axes = jax.tree_util.tree_map(lambda _: None, base)._replace(W=0)
    opts = tx.Options(definition="hoop", twist=twist)
    sweep = jax.jit(jax.vmap(lambda p, P: tx.ramp(p, P, opts=opts), in_axes=(axes, None)))
    P, P_wide = jnp.asarray(P_KPA / 1000.0), jnp.asarray(P_WIDE_KPA / 1000.0)
    t0 = time.perf_counter()
    jax.block_until_ready(sweep(params, P))
    t_first = time.perf_counter() - t0
    load_sj = _load_avg()
    t_grid, (s, lp) = best_of(lambda: jax.block_until_ready(sweep(params, P)), 2 if quick else 3)
    t_wide, (s_w, lp_w) = best_of(lambda: jax.block_until_ready(sweep(params, P_wide)), 2 if quick else 3)
    ok = np.asarray(s.ok)
    psi = np.asarray(s.psi_per_L)

    bt = BatchedTextile(base, N_QUAD, "hoop")  # constants built outside the timing
    load_np = _load_avg()
    t_np, g = best_of(lambda: solve_grid(bt, WIDTHS, P_KPA / 1000.0), 3)
    t_np_w, g_w = best_of(lambda: solve_grid(bt, WIDTHS, P_WIDE_KPA / 1000.0), 3)
    t_np_full, _ = best_of(lambda: solve_grid(bt, WIDTHS, P_KPA / 1000.0, full_path=True), 3)
    t_np_old, g_old = best_of(lambda: solve_grid_march(bt, WIDTHS, P_KPA / 1000.0), 3)
    n_states = N_W * N_P
    np_us, np_w_us, np_full_us, np_old_us = (1e6 * t / n_states for t in (t_np, t_np_w, t_np_full, t_np_old))
    chk, chk_w = compare(g, s, lp), compare(g_w, s_w, lp_w)
    old_masks = all(np.array_equal(g_old[f], np.asarray(getattr(s, f)))
                    for f in ("ok", "converged", "stable", "admissible"))
    np_diff = max(chk["psi"], chk_w["psi"])
    agree = (chk["masks"] and chk_w["masks"] and chk["found"] and chk_w["found"]
             and max(chk["pcrit_rel"], chk_w["pcrit_rel"]) < 1e-9)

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
    same = "same P_crit and flags" if agree else "P_crit/flags DIFFER"
    note = (f"batched NumPy (volume path, P_crit, states; analytic J; {same}, also 0-300 kPa); "
            f"its pressure-march-only predecessor {np_old_us:.0f} us; per-state Newton {base_us:.0f} us "
            f"({n_b} states)"
            + (f"; old SLSQP+secant {old_us / 1e3:.0f} ms/state" if old_us else "")
            + ("; softjax twisting solve" if twist else ""))
    r = row(f"textile {N_W}x{N_P} (hoop)", t_grid, n_states, np_us, max(np_diff, diff), note,
            first_s=t_first, old_us=old_us, ok=int(ok.sum()), baseline_failures=n_fail, newton_us=base_us,
            numpy_ok=chk["numpy_ok"], numpy_masks_equal=chk["masks"] and chk_w["masks"],
            numpy_y_diff=max(chk["y"], chk_w["y"]),
            numpy_pcrit_rel_diff=max(chk["pcrit_rel"], chk_w["pcrit_rel"]),
            numpy_march_us=np_old_us, numpy_full_path_us=np_full_us, sj_wide_us=1e6 * t_wide / n_states,
            numpy_wide_us=np_w_us,
            numpy_work=g["work"])
    if verbose:
        wk = g["work"]
        print(f"textile: {N_W} widths x {N_P} pressures ({'twisting' if twist else 'untwisted'} solve), ok "
              f"{ok.sum()}/{ok.size}; compile+first {t_first:.1f} s, timed {t_grid:.3f} s "
              f"({r['sj_us']:.1f} us/state; {load_sj})")
        print(f"  batched NumPy, same work: {np_us:.1f} us/state ({load_np}); volume path "
              f"{wk['path_samples']} samples / {wk['path_iterations']} Newton steps, P_crit "
              f"{wk['refine_trips']} trips, {wk['states_solved']} states / {wk['state_iterations']} Newton "
              f"steps ({np_full_us:.1f} us/state marching the whole path to v = {tx.Options().v_path[1]:g} "
              f"as softjax's scan does)")
        print(f"    vs softjax on {P_KPA[0]:g}-{P_KPA[-1]:g} kPa: {_check_line(chk)}")
        print(f"  0-300 kPa grid ({N_W} x {N_P}, ok {chk_w['ok']}/{ok.size}): softjax "
              f"{1e6 * t_wide / n_states:.1f} us/state, batched NumPy {np_w_us:.1f} us/state "
              f"({g_w['work']['states_solved']} states below P_crit solved)")
        print(f"    vs softjax: {_check_line(chk_w)}")
        print(f"  earlier batched NumPy (pressure march + Hermite fill, no volume path / P_crit) "
              f"{np_old_us:.1f} us/state on {P_KPA[0]:g}-{P_KPA[-1]:g} kPa, masks "
              f"{'equal' if old_masks else 'DIFFER'}")
        print(f"  per-state Newton {base_us:.0f} us ({n_b} states, {n_fail} not converged)"
              + (f", old SLSQP+secant {old_us:.0f} us" if old_us else "")
              + f"; max |psi/L diff| {np.degrees(diff):.1e} deg/mm ({_load_avg()})")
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
