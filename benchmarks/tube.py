"""Tube benchmarks: softjax batched, warm-started solves vs a careful NumPy/SciPy per-state solve.

Two rows of ``benchmarks/run_all.py``:

* :func:`ramp_row` -- tube ramp alone: 181 fibre angles (+-alpha, 0..90 deg) x 81 pressures (0..40 kPa),
  Elastosil M4601, thesis geometry. softjax: ``jit(vmap over angles of tube.ramp)`` with
  ``Options(check_limit=False)`` (no limit search; every state still carries its status flags), timed
  after compilation (best of 3).
* :func:`map_row` -- the +-alpha extension map 181 x 81 (``softjax.maps.extension_map``, Smooth-Sil 950,
  0..80 kPa, with the limit curve, stability and admissibility of every cell), the second call timed.

Baseline (issue 24, both rows): benchmarks/_numpy_batched.py -- plain NumPy vectorised over ALL states
at once doing the same work as softjax: analytic Jacobian, Cramer 3x3 solves, damped Newton with
softjax's stopping rule (||r|| <= 1e-10, Armijo, polishing step), a coarse pressure march (every 8th
pressure) and one batched Newton of every other cell from a cubic Hermite predictor; in the map row also
the limit curve (ri-controlled path, first maximum refined by regula falsi on dP/dri), stability
(Hessian = M J, Sylvester) and admissibility of every cell. Timed on the full grid (best of 3), its
answers compared with softjax's (lambda_z on ok cells, mask, limit curve).

For reference (note column, ``loop_us``) the previous per-state baselines of benchmarks/_numpy_tube.py
are still timed on a few angles: a per-state NumPy residual with ``scipy.optimize.root`` (hybr) and the
analytic Jacobian, or a damped Newton with the complex-step Jacobian, warm-started along the pressures
(no limit search, no stability check); the ramp row also times the pre-issue-13 baseline.

    python benchmarks/tube.py            # both rows, full grids
    python benchmarks/tube.py --quick    # small grids (smoke run)
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import jax
import jax.numpy as jnp
import numpy as np
from scipy.optimize import root

sys.path.insert(0, str(Path(__file__).resolve().parent))

import _numpy_batched as nb  # noqa: E402
import _numpy_tube as npt  # noqa: E402
from _common import best_of, print_table, row  # noqa: E402

from softjax import maps, tube  # noqa: E402
from softjax.core.quadrature import gauss_legendre  # noqa: E402

QUAD = tube.QUAD
OPTS = tube.Options(check_limit=False)


# ------------------------------------------------------------ the pre-issue-13 baseline (reference)
def old_numpy_equations(y, p, P, quad=(6, 2)):  # all Gauss (softjax.tube.QUAD = (0, 2) is closed form)
    """The previous baseline's residual: quadrature rebuilt on every call, loops over layers."""
    lam, ri, tau = y[0], y[1] * p.Ri, y[2] / p.Ri
    Ri, Rm = p.Ri, p.Ri + p.wall
    Ro = Rm + p.fibre_layer
    VL, Vk = np.pi * (Ro**2 - Rm**2), p.density * np.pi * p.r_f**2
    nf = len(p.alpha)
    c1f, c2f = VL / (VL + nf * Vk), Vk / (VL + nf * Vk)
    R, w, c1, c2 = [], [], [], []
    for a, b, n, cc1, cc2 in ((Ri, Rm, quad[0], 1.0, 0.0), (Rm, Ro, quad[1], c1f, c2f)):
        Rx, wx = gauss_legendre(n, a, b)
        R.append(Rx)
        w.append(wx)
        c1.append(np.full(n, cc1))
        c2.append(np.full(n, cc2))
    R, w, c1, c2 = map(np.concatenate, (R, w, c1, c2))
    r = np.sqrt(ri**2 + (R**2 - Ri**2) / lam)
    A, Bq, C = R / (r * lam), r / R, r * tau * lam
    W1 = 0.5 * c1 * p.mu
    ca, sa = np.cos(np.asarray(p.alpha))[:, None], np.sin(np.asarray(p.alpha))[:, None]
    st, sz = Bq * ca + C * sa, lam * sa * np.ones_like(R)
    I4 = st**2 + sz**2
    W4 = 0.5 * c2 * p.E * (np.sqrt(I4) - 1.0) / np.sqrt(I4)
    srr = 2 * W1 * A**2
    stt = 2 * W1 * (Bq**2 + C**2) + np.sum(2 * W4 * st**2, 0)
    szz = 2 * W1 * lam**2 + np.sum(2 * W4 * sz**2, 0)
    stz = 2 * W1 * C * lam + np.sum(2 * W4 * st * sz, 0)
    wdr = w * R / (r * lam)
    R1 = np.sum(wdr * (stt - srr) / r) - P
    R2 = np.pi * np.sum(wdr * (2 * szz - srr - stt) * r)
    R3 = 2 * np.pi * np.sum(wdr * stz * r**2)
    return np.array([R1 / p.mu, R2 / (p.mu * Ri**2), R3 / (p.mu * Ri**3)])


def old_scipy_ramp(p, pressures):
    y = np.array([1.0, 1.0, 0.0])
    out = []
    for P in pressures:
        sol = root(old_numpy_equations, y, args=(p, P), method="hybr", options={"xtol": 1e-13})
        if sol.success and np.linalg.norm(sol.fun) < 1e-9:
            y = sol.x
        out.append(sol.x)
    return np.array(out)


# ------------------------------------------------------------------------------ baseline timing
def _timed(fn, repeat):
    best, out = float("inf"), None
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t0)
    return best, out


def time_baseline(base, alphas_rad, pressures_mpa, with_old=True, repeat=2):
    """Per-state times (us) of the NumPy baselines on the given angles (+-alpha) along the pressures
    (per angle the best of ``repeat`` runs, as softjax's best of 3).

    Returns dict: newton_us, root_us, old_us (or None), ys {alpha index: (m, 3)}, oks.
    """
    t = {"newton": 0.0, "root": 0.0, "old": 0.0}
    ys, oks = {}, {}
    for i, a in enumerate(alphas_rad):
        nt = npt.NumpyTube.of(base, alpha=[a, -a])  # built outside the timing (per-design constants)
        for m in ("newton", "root"):
            dt, (y, ok) = _timed(lambda m=m, nt=nt: npt.scipy_ramp(nt, pressures_mpa, method=m), repeat)
            t[m] += dt
            if m == "newton":
                ys[i], oks[i] = y, ok
        if with_old:
            p = base._replace(alpha=np.array([a, -a]))
            t["old"] += _timed(lambda p=p: old_scipy_ramp(p, pressures_mpa), repeat)[0]
    n = len(alphas_rad) * len(pressures_mpa)
    return {"newton_us": 1e6 * t["newton"] / n, "root_us": 1e6 * t["root"] / n,
            "old_us": 1e6 * t["old"] / n if with_old else None, "ys": ys, "oks": oks, "n": n}


def _baseline_note(b):
    best = "Newton+complex-step J" if b["newton_us"] <= b["root_us"] else "root(hybr)+analytic J"
    other = (f"root(hybr)+analytic J {b['root_us']:.0f} us" if best.startswith("Newton")
             else f"Newton {b['newton_us']:.0f} us")
    old = f", old baseline {b['old_us']:.0f} us" if b.get("old_us") is not None else ""
    return best, f"{other}{old}; {b['n']} states timed"


# ------------------------------------------------------------------------------ row 2: ramp
def ramp_row(quick=False, verbose=True):
    """Tube ramp alone (Elastosil, 0..40 kPa) vs the NumPy/SciPy baseline. Returns a row dict."""
    n_alpha, n_p = (46, 81) if quick else (181, 81)
    sub = (5, 30) if quick else (20, 60, 120, 170)  # angle indices of the grid timed with the baseline
    alphas = jnp.deg2rad(jnp.linspace(0.0, 90.0, n_alpha))
    pressures = jnp.linspace(0.0, 40.0, 81) * 1e-3
    base = tube.make_params((40.0, -40.0), elastomer="Elastosil M4601")

    def grid(alphas, pressures):
        one = lambda a: tube.ramp(base._replace(alpha=jnp.stack([a, -a])), pressures, opts=OPTS)[0]
        return jax.vmap(one)(alphas)

    t0 = time.perf_counter()
    compiled = jax.jit(grid).lower(alphas, pressures).compile()
    t_compile = time.perf_counter() - t0
    t_grid, st = best_of(lambda: jax.block_until_ready(compiled(alphas, pressures)), 3)
    n_states = n_alpha * n_p
    conv = np.asarray(st.converged)

    # the batched NumPy baseline: every state at once, states only (no limit), full grid
    a_np, p_np = np.asarray(alphas), np.asarray(pressures)
    t_np, m = best_of(lambda: nb.tube_map(base, a_np, p_np, with_limit=False), 3)
    np_us = 1e6 * t_np / n_states
    sj_ok = np.asarray(st.ok)
    both = sj_ok & m.ok
    ref = np.stack([np.asarray(st.lambda_z), np.asarray(st.ri), np.asarray(st.tau) * base.Ri])
    mine = np.stack([m.lambda_z, m.ri, m.tau * base.Ri])
    diff = float(np.max(np.abs(ref[:, both] - mine[:, both]))) if both.any() else float("nan")
    n_mask = int(np.sum(sj_ok != m.ok))

    sub_a = np.asarray(alphas)[list(sub)]
    b = time_baseline(base, sub_a, np.asarray(pressures))
    loop_diff = 0.0
    for i, j in enumerate(sub):
        ref = np.stack([np.asarray(st.lambda_z[j]), np.asarray(st.ri[j]) / base.Ri,
                        np.asarray(st.tau[j]) * base.Ri], 1)
        ok_j = b["oks"][i] & conv[j]
        loop_diff = max(loop_diff, float(np.max(np.abs(b["ys"][i][ok_j] - ref[ok_j]))))
    best, note = _baseline_note(b)
    loop_us = min(b["newton_us"], b["root_us"])
    r = row(f"tube ramp {n_alpha}x{n_p} (Elastosil)", t_grid, n_states, np_us, diff,
            f"batched NumPy (all states, Hermite fill, stability); ok differ {n_mask}; per-state loop "
            f"{loop_us:.0f} us ({best}; {note})",
            compile_s=t_compile, converged=int(conv.sum()), loop_us=loop_us, loop_diff=loop_diff,
            old_us=b["old_us"], newton_us=b["newton_us"], root_us=b["root_us"], mask_differ=n_mask)
    if verbose:
        print(f"tube ramp: {n_alpha} angles x {n_p} pressures, Elastosil, quadrature {QUAD}, device "
              f"{jax.devices()[0].platform}; compile {t_compile:.1f} s, grid {t_grid:.3f} s "
              f"({r['sj_us']:.2f} us/state), converged {conv.sum()}/{n_states}")
        print(f"  batched NumPy: {t_np:.3f} s ({np_us:.2f} us/state), ok {int(m.ok.sum())} (softjax "
              f"{int(sj_ok.sum())}, {n_mask} differ), max |y diff| on common ok cells {diff:.1e}, "
              f"{m.path.repaired} angles re-marched")
        print(f"  per-state loops: Newton (complex-step J) {b['newton_us']:.0f} us, scipy root hybr "
              f"(analytic J) {b['root_us']:.0f} us, old baseline (hybr, FD J, quadrature per call) "
              f"{b['old_us']:.0f} us; max |diff| {loop_diff:.1e}")
    return r


# ------------------------------------------------------------------------------ row 1: map
def map_row(quick=False, verbose=True):
    """+-alpha extension map (Smooth-Sil 950, 0..80 kPa, limit curve) vs the baseline. Row dict."""
    n_alpha, n_p = (46, 81) if quick else (181, 81)
    sub = (10, 25) if quick else (10, 60, 100, 140, 170)  # angle indices of the grid
    alpha_deg = np.linspace(0.0, 90.0, n_alpha)
    p_kpa = np.linspace(0.0, 80.0, n_p)
    params = tube.make_params((40.0, -40.0), elastomer="Smooth-Sil 950")
    call = lambda: maps.extension_map(alpha_deg=alpha_deg, pressure_kpa=p_kpa, params=params, progress=False)
    t0 = time.perf_counter()
    call()
    t_first = time.perf_counter() - t0
    t_map, res = best_of(call, 2)
    n_states = n_alpha * n_p

    lz = res.outputs["lambda_z"]
    lc = res.limit_curve
    # the batched NumPy baseline: the same map (limit curve, stability, admissibility), full grid
    t_np, m = best_of(lambda: nb.tube_map(params, np.deg2rad(alpha_deg), p_kpa * 1e-3), 3)
    np_us = 1e6 * t_np / n_states
    both = m.ok & ~res.mask
    diff = float(np.max(np.abs(m.lambda_z[both] - lz[both]))) if both.any() else float("nan")
    n_mask = int(np.sum(res.mask != ~m.ok))
    same_lc = bool(np.array_equal(np.isfinite(lc), np.isfinite(m.limit_kpa)))
    f = np.isfinite(lc) & np.isfinite(m.limit_kpa)
    lc_diff = float(np.max(np.abs(lc[f] - m.limit_kpa[f]))) if f.any() else 0.0

    b = time_baseline(params, np.deg2rad(alpha_deg[list(sub)]), p_kpa * 1e-3, with_old=False)
    loop_diff = 0.0
    for i, j in enumerate(sub):
        ok_j = b["oks"][i] & np.isfinite(lz[j])
        loop_diff = max(loop_diff, float(np.max(np.abs(b["ys"][i][ok_j, 0] - lz[j][ok_j]))))
    best, note = _baseline_note(b)
    loop_us = min(b["newton_us"], b["root_us"])
    r = row(f"tube map {n_alpha}x{n_p} (+-a, Smooth-Sil)", t_map, n_states, np_us, diff,
            f"batched NumPy (limit curve, stability, all states); mask differ {n_mask}, limit |diff| "
            f"{lc_diff:.1e} kPa; per-state loop {loop_us:.0f} us ({best}, no limit/stability)",
            first_s=t_first,
            masked=int(res.mask.sum()), limits=int(np.isfinite(lc).sum()), loop_us=loop_us,
            loop_diff=loop_diff, mask_differ=n_mask, limit_diff_kpa=lc_diff, same_limit_set=same_lc)
    if verbose:
        print(f"extension map: {n_alpha} x {n_p}, Smooth-Sil 950; first call (compile) {t_first:.1f} s, "
              f"second {t_map:.3f} s ({r['sj_us']:.2f} us/state), {res.mask.sum()} masked cells, "
              f"limit point found at {np.isfinite(lc).sum()} of {n_alpha} angles")
        print(f"  batched NumPy: {t_np:.3f} s ({np_us:.2f} us/state), {int((~m.ok).sum())} masked "
              f"({n_mask} cells differ from softjax), limit found at {int(np.isfinite(m.limit_kpa).sum())} "
              f"angles (same set: {same_lc}), max |limit diff| {lc_diff:.1e} kPa, max |lambda_z diff| "
              f"{diff:.1e}, "
              f"{m.path.repaired} angles re-marched")
        print(f"  per-state loops ({note}): Newton {b['newton_us']:.0f} us, root(hybr) "
              f"{b['root_us']:.0f} us; "
              f"max |lambda_z diff| {loop_diff:.1e}")
    return r


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="small grids, fewer baseline angles")
    ap.add_argument("--only", choices=("ramp", "map"), default=None)
    a = ap.parse_args()
    rows = []
    if a.only in (None, "map"):
        rows.append(map_row(a.quick))
    if a.only in (None, "ramp"):
        rows.append(ramp_row(a.quick))
    print()
    print_table(rows)


if __name__ == "__main__":
    main()
