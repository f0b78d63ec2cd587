"""Bending tube kappa(P): softjax bending.ramp per angle vs batched NumPy (same limit search and flags).

Grid: 91 fibre angles (0..90 deg, symmetric +-alpha) x 81 pressures (0..80 kPa), thesis geometry, mu_bar =
78 kPa. softjax: the map path, one :func:`softjax.bending.ramp` per angle (``lax.map``; what
``softjax map bending`` computes: per-angle limit search, every state from a Chebyshev start and one
checked model evaluation) with the default ``bending.Options()`` (every state carries the contract's
status fields: converged, stable, admissible, ok), timed after compilation (best of ``--repeat``),
interleaved with the pre-issue-24 path (:func:`softjax.bending.solve_batch`, independent cold solves),
whose time, largest relative kappa difference and flag identity are printed too. Baseline: a NumPy
port of the same equations (closed-form sigma_zz, the same
Gauss-Legendre points, tables built once per angle outside the timing), one scalar root per state along
the pressures of each angle (no status checks), two ways, the faster being the baseline:

* ``scipy.optimize.brentq`` on a bracket warm-started from the previous state (lower end = previous
  kappa, kappa(P) increasing; upper end from the secant predictor, widened until it brackets);
* Newton with the analytic dM/dkappa, started from the same secant predictor (brentq as a fallback).

The pre-issue-13 baseline (brentq from a cold bracket [0, 2 M/slope]) is timed too, for reference.

Since issue 24 the row's baseline is the batched NumPy one (benchmarks/_numpy_batched.py ``bend_map``),
doing the work of ``bending.ramp``: the limit search of every angle (48 samples of P(kappa) on the
covered range, the angle-free terms once per sample; a first maximum refined by Newton on
dM/dkappa = 0 with the analytic d2M/dkappa2; all angles at once), then every state at once by Newton
with the analytic dM/dkappa, the coarse pressures (every 16th and the last) from the cubic Hermite
inverse of the limit samples and the rest from the quintic Hermite predictor between them (analytic
dkappa/dP and d2kappa/dP2; ~0.3 Newton steps per state); softjax's
flags (converged, stable, admissible against the covered range and its largest pressure, below the
limit, ok); full grid, best of 3. The row compares the limits (found flags, curvature and pressure),
kappa on the ok cells and the ok masks. The pre-limit batched baseline (``bend_map(limit=False)``: no
limit search, no below-limit flag, a sequential coarse march) is timed too and printed beside it;
the per-state loops above stay in the note column.

    python benchmarks/bending.py             # brentq on every angle
    python benchmarks/bending.py --quick     # brentq on every 10th angle, extrapolated per state
"""

from __future__ import annotations

import argparse
import copy
import math
import os
import sys
import time
from pathlib import Path

import jax
import jax.numpy as jnp
import numpy as np
from scipy.optimize import brentq

sys.path.insert(0, str(Path(__file__).resolve().parent))

import _numpy_batched as nb  # noqa: E402
from _common import best_of, print_table, row  # noqa: E402

from softjax import bending  # noqa: E402

N_ALPHA, N_P = 91, 81
XTOL, RTOL = 1e-15, 4 * np.finfo(float).eps


class NumpyBend:
    """(M_mat(kappa), dM_mat/dkappa, M_cap(P)) for one symmetric angle (hand-written port, mm MPa)."""

    def __init__(self, params, alpha):
        opts = bending.Options()
        q = opts.quad
        p = params._replace(alpha=jnp.array([alpha, -alpha]))
        d_e, w_e, mu_e = (np.asarray(x) for x in bending.quadrature_points(p, p.Ri, p.Ro, q.n_rho, q.n_phi))
        d_f, w_f, mu_f = (np.asarray(x) for x in bending.quadrature_points(
            p, p.Ro, p.Ro + p.fibre_layer, q.n_layer, q.n_phi))
        c1, c2 = (float(c) for c in bending.fibre_fractions(p))
        self.d_e, self.wm_e, self.d_f = d_e, w_e * mu_e * d_e, d_f
        self.wm_f, self.wd_f = w_f * c1 * mu_f * d_f, w_f * d_f
        self.d2_e, self.d2_f = d_e * d_e, d_f * d_f
        self.E2 = 2.0 * c2 * float(p.E)
        self._set_alpha(alpha)
        self.cap = 2.0 * float(p.Ri) ** 3 * float(bending.cap_integral(p, opts=opts))

    def _set_alpha(self, alpha):
        self.c2a, self.s2 = math.cos(alpha) ** 2, math.sin(alpha) ** 2
        self.E2s2 = self.E2 * self.s2

    def with_alpha(self, alpha):
        """The same tube at another (symmetric) fibre angle: tables kept, O(1)."""
        m = copy.copy(self)
        m._set_alpha(float(alpha))
        return m

    def solve(self, P, k0=None, max_iter=50):
        """kappa at pressure P (MPa): Newton with the analytic slope from ``k0`` (default the
        linearised P/P'(0)), brentq as the fallback."""
        Mc = self.m_cap(P)
        if Mc <= 0.0:
            return 0.0
        k = Mc / self.m_and_slope(0.0)[1] if k0 is None else float(k0)
        for _ in range(max_iter):
            m, dm = self.m_and_slope(k)
            dk = (m - Mc) / dm
            k -= dk
            if abs(dk) <= XTOL + RTOL * abs(k):
                return k
        return kappa_brentq(self, [P])[0]

    def m_mat(self, k):
        """Material moment: sum w mu (lam - lam^-3) d + fibre layer (c1 mu (lam - lam^-3) + 2 c2 E s2
        lam (1 - 1/sqrt(c2a + lam^2 s2))) d, lam = 1 + kappa d."""
        lam = 1.0 + k * self.d_e
        m = np.dot(self.wm_e, lam - lam**-3)
        lam = 1.0 + k * self.d_f
        sq = np.sqrt(self.c2a + lam * lam * self.s2)
        return m + np.dot(self.wm_f, lam - lam**-3) + self.E2s2 * np.dot(self.wd_f, lam * (1.0 - 1.0 / sq))

    def m_and_slope(self, k):
        """(M_mat, dM_mat/dkappa) analytically."""
        lam = 1.0 + k * self.d_e
        il3 = lam**-3
        m = np.dot(self.wm_e, lam - il3)
        dm = np.dot(self.wm_e * self.d_e, 1.0 + 3.0 * il3 / lam)
        lam = 1.0 + k * self.d_f
        il3 = lam**-3
        sq = np.sqrt(self.c2a + lam * lam * self.s2)
        m += np.dot(self.wm_f, lam - il3) + self.E2s2 * np.dot(self.wd_f, lam * (1.0 - 1.0 / sq))
        dm += (np.dot(self.wm_f * self.d_f, 1.0 + 3.0 * il3 / lam)
               + self.E2s2 * np.dot(self.wd_f * self.d_f, 1.0 - 1.0 / sq + lam * lam * self.s2 / sq**3))
        return m, dm

    def m_cap(self, P):
        return P * self.cap


def _predict(k1, p1, k2, p2, n_ok, P, cold):
    if n_ok >= 2 and p1 != p2:
        return k1 + (k1 - k2) * (P - p1) / (p1 - p2)
    return max(k1, cold)


def kappa_brentq_cold(model: NumpyBend, pressures):
    """The pre-issue-13 baseline: brentq from [0, 2 M_cap/slope], doubling the upper end."""
    h = 1e-7
    slope = (model.m_mat(h) - model.m_mat(-h)) / (2 * h)
    out = np.empty(len(pressures))
    for i, P in enumerate(pressures):
        Mc = model.m_cap(P)
        f = lambda k, Mc=Mc: model.m_mat(k) - Mc  # noqa: E731
        hi = 2.0 * Mc / slope + 1e-12
        while f(hi) < 0:
            hi *= 2.0
        out[i] = brentq(f, 0.0, hi, xtol=XTOL, rtol=RTOL)
    return out


def kappa_brentq(model: NumpyBend, pressures):
    """brentq per state, bracket warm-started along the (ascending) pressures."""
    slope0 = model.m_and_slope(0.0)[1]
    out = np.empty(len(pressures))
    k1 = p1 = k2 = p2 = 0.0
    n_ok = 0
    for i, P in enumerate(pressures):
        Mc = model.m_cap(P)
        if Mc <= 0.0:
            out[i] = 0.0
            continue
        f = lambda k, Mc=Mc: model.m_mat(k) - Mc  # noqa: E731
        lo = k1
        guess = _predict(k1, p1, k2, p2, n_ok, P, Mc / slope0)
        step = max(guess - lo, 1e-12) * 1.05
        hi = lo + step
        while f(hi) < 0:
            lo, step = hi, 2.0 * step
            hi = lo + step
        out[i] = k = brentq(f, lo, hi, xtol=XTOL, rtol=RTOL)
        k1, p1, k2, p2, n_ok = k, P, k1, p1, n_ok + 1
    return out


def kappa_newton(model: NumpyBend, pressures, max_iter=50):
    """Newton with the analytic slope per state, started from the secant predictor (brentq fallback)."""
    slope0 = model.m_and_slope(0.0)[1]
    out = np.empty(len(pressures))
    k1 = p1 = k2 = p2 = 0.0
    n_ok = 0
    for i, P in enumerate(pressures):
        Mc = model.m_cap(P)
        if Mc <= 0.0:
            out[i] = 0.0
            continue
        k = _predict(k1, p1, k2, p2, n_ok, P, Mc / slope0)
        for _ in range(max_iter):
            m, dm = model.m_and_slope(k)
            dk = (m - Mc) / dm
            k -= dk
            if abs(dk) <= XTOL + RTOL * abs(k):
                break
        else:
            k = kappa_brentq(model, [P])[0]
        out[i] = k
        k1, p1, k2, p2, n_ok = k, P, k1, p1, n_ok + 1
    return out


def bending_row(quick=False, subset=None, repeat=5, batch_size=16, verbose=True):
    """kappa(P) 91 x 81: softjax solve_batch vs the brentq / Newton baselines. Returns a row dict."""
    subset = (10 if quick else 1) if subset is None else subset
    params = bending.make_params()
    alphas = np.deg2rad(np.linspace(0.0, 90.0, N_ALPHA))
    pressures = np.linspace(0.0, 80.0, N_P) / 1000.0
    AA, PP = (x.ravel() for x in np.meshgrid(alphas, pressures, indexing="ij"))

    def grid(al, pr):  # the pre-issue-24 path: independent cold solves, kept for the record
        return jax.block_until_ready(bending.solve_batch(
            params._replace(alpha=jnp.stack([al, -al], axis=1)), pr, batch_size=batch_size))

    # the map path (what softjax map bending computes): one bending.ramp per angle (per-angle limit
    # search, every pressure from the Chebyshev start, one checked evaluation per state)
    ramp_map = jax.jit(lambda al, pr: jax.lax.map(
        lambda a: bending.ramp(params._replace(alpha=jnp.stack([a, -a])), pr), al))

    def ramps(al, pr):
        return jax.block_until_ready(ramp_map(al, pr))

    t0 = time.perf_counter()
    st, lp = ramps(jnp.asarray(alphas), jnp.asarray(pressures))
    t_first = time.perf_counter() - t0
    t0 = time.perf_counter()
    st_old = grid(AA, PP)
    t_first_old = time.perf_counter() - t0
    t_jax, t_old = float("inf"), float("inf")
    for _ in range(2 if quick else repeat):  # interleaved: the machine's load hits both alike
        t, (st, lp) = best_of(lambda: ramps(jnp.asarray(alphas), jnp.asarray(pressures)), 1)
        t_jax = min(t_jax, t)
        t, st_old = best_of(lambda: grid(AA, PP), 1)
        t_old = min(t_old, t)
    st = jax.tree_util.tree_map(lambda v: np.asarray(v).ravel(), st)
    lp = jax.tree_util.tree_map(np.asarray, lp)
    n = AA.size
    old_us = 1e6 * t_old / n
    okj_old = np.asarray(st_old.ok)
    same = okj_old & np.asarray(st.ok) & (PP > 0)  # at P = 0 both are rounding (|kappa| ~ 1e-17)
    kold = np.asarray(st_old.kappa)
    rel_old = float(np.max(np.abs(st.kappa[same] - kold[same]) / np.abs(kold[same])))
    flags_same = all(np.array_equal(np.asarray(getattr(st_old, f)), getattr(st, f))
                     for f in ("ok", "converged", "stable", "admissible"))

    idx = list(range(0, N_ALPHA, subset))
    models = {i: NumpyBend(params, alphas[i]) for i in idx}  # NumPy tables built outside the timing
    times, refs = {}, {}
    for name, fn in (("brentq", kappa_brentq), ("newton", kappa_newton), ("cold", kappa_brentq_cold)):
        t0 = time.perf_counter()
        refs[name] = {i: fn(models[i], pressures) for i in idx}
        times[name] = 1e6 * (time.perf_counter() - t0) / (len(idx) * N_P)
    kj = np.asarray(st.kappa).reshape(N_ALPHA, N_P)
    diff = max(max(np.max(np.abs(kj[i] - r)) for i, r in refs[k].items()) for k in ("brentq", "newton"))
    loop_diff = diff
    best = "brentq" if times["brentq"] <= times["newton"] else "newton"
    other = "newton" if best == "brentq" else "brentq"
    labels = {"brentq": "brentq (warm bracket)", "newton": "Newton (analytic slope)"}
    # the batched NumPy baseline, the work of bending.ramp: limit search of every angle, then every state
    # at once, softjax's flags (tables built outside the timing); the pre-limit one (no limit search)
    # interleaved with it
    bc = nb.bend_consts(params)
    t_np = t_np_old = float("inf")
    for _ in range(3):
        t, bm = best_of(lambda: nb.bend_map(bc, alphas, pressures), 1)
        t_np = min(t_np, t)
        t, _ = best_of(lambda: nb.bend_map(bc, alphas, pressures, limit=False), 1)
        t_np_old = min(t_np_old, t)
    np_us, np_old_us = 1e6 * t_np / n, 1e6 * t_np_old / n
    okj = np.asarray(st.ok).reshape(N_ALPHA, N_P)
    both = okj & bm.ok
    diff = float(np.max(np.abs(kj[both] - bm.kappa[both]))) if both.any() else float("nan")
    n_ok_diff = int(np.sum(okj != bm.ok))
    lim = bm.limit
    lim_same = bool(np.array_equal(lim.found, lp.found))
    lim_rel = float(max(np.max(np.abs(lim.control / lp.control - 1.0)),
                        np.max(np.abs(lim.load / lp.load - 1.0))))
    note = (f"batched NumPy (limit search + all states, Hermite predictors, flags); limits found "
            f"{int(lim.found.sum())} (same {lim_same}, rel diff {lim_rel:.0e}); ok differ {n_ok_diff}; "
            f"NumPy without the limit search {np_old_us:.1f} us/state; old solve_batch "
            f"{old_us:.1f} us/state; per-state loops: "
            f"{labels[best]} {times[best]:.0f} us, {labels[other]} {times[other]:.0f} us, old cold brentq "
            f"{times['cold']:.0f} us ({len(idx)}/{N_ALPHA} angles)")
    r = row(f"bending kappa(P) {N_ALPHA}x{N_P}", t_jax, n, np_us, diff, note, first_s=t_first,
            brentq_us=times["brentq"], newton_us=times["newton"], cold_us=times["cold"], loop_us=times[best],
            loop_diff=loop_diff, ok_differ=n_ok_diff, old_us=old_us, old_first_s=t_first_old,
            old_rel_diff=rel_old, old_flags_same=flags_same, np_nolimit_us=np_old_us, limit_same=lim_same,
            limit_rel_diff=lim_rel)
    if verbose:
        print(f"bending: {N_ALPHA} x {N_P} = {n} states, quadrature {bending.Options().quad}, device "
              f"{jax.devices()[0].platform}, bending.ramp per angle (lax.map); compile+first "
              f"{t_first:.1f} s, timed {t_jax * 1e3:.1f} ms ({r['sj_us']:.2f} us/state); all ok "
              f"{bool(np.all(st.ok))}, max iterations {int(np.max(st.iterations))}")
        print(f"  old path solve_batch(batch_size={batch_size}): compile+first {t_first_old:.1f} s, "
              f"{old_us:.2f} us/state; max rel kappa diff {rel_old:.1e}, flags identical {flags_same}")
        load = " ".join(f"{x:.2f}" for x in os.getloadavg())
        print(f"  per state: softjax {r['sj_us']:.2f} us, batched NumPy {np_us:.2f} us (limit search + "
              f"states, {t_np * 1e3:.1f} ms), batched NumPy without the limit search {np_old_us:.2f} us "
              f"({t_np_old * 1e3:.1f} ms); load average {load}")
        print(f"  batched NumPy vs softjax: limits found {int(lim.found.sum())} (softjax "
              f"{int(lp.found.sum())}, same {lim_same}), max rel limit diff (kappa, P) {lim_rel:.1e}; ok "
              f"{int(bm.ok.sum())} (softjax {int(okj.sum())}, {n_ok_diff} differ), max |kappa diff| "
              f"{diff:.1e} rad/mm")
        print(f"  per-state loops: brentq warm {times['brentq']:.1f} us, Newton {times['newton']:.1f} us, "
              f"old brentq cold {times['cold']:.1f} us; max |kappa diff| {loop_diff:.1e} rad/mm")
    return r


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="baselines on every 10th angle, 2 softjax repeats")
    ap.add_argument("--subset", type=int, default=None, help="time the baselines on every N-th angle")
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--batch-size", type=int, default=16, help="chunk size of bending.solve_batch")
    a = ap.parse_args()
    r = bending_row(a.quick, a.subset, a.repeat, a.batch_size)
    print()
    print_table([r])


if __name__ == "__main__":
    main()
