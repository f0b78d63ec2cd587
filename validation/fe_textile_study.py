"""FE cross-check of the textile actuator that bends and twists: FElupe (softjax.fe.textile_fe) vs the model.

The source's FE case (thesis B.4): a closed cylinder of the two HGO textiles, the top (Raschel knit,
C = 0.64 MPa, k1 = 0.12 MPa, k2 = 0.52, stiff along its course) and the bottom (Tricot knit, C = 0.99
MPa, k1 = 0.017 MPa, k2 = 1.1, stiff along its wale), with both knits' wale along the axis or at an angle
theta to it; here at the glove's width (W = 11.019 mm, Ri = W/pi = 3.51 mm, wall T = 0.6 mm) and
theta = 0, 10 and 30 deg (both knits, ``make_params(top_wale_angle=theta, bottom_wale_angle=theta)``).

* **Sweep**: a pressure ramp 20, 40, ... kPa up to the glove's 240 kPa or the FE limit point (the ramp
  stops where FElupe finds no state on the loaded branch: ballooning), FE bend and twist per unit
  reference length in the middle third of a 12 Ri tube against the analytical ``psi_per_L`` and
  ``twist_per_L`` of both pressure definitions ("hoop", the source's and the default, and "energy"), and
  the expansion ri/Ri.
* **Mesh convergence** at theta = 10 deg, 100 and 200 kPa: four meshes refined uniformly (elements
  round x along x through the wall), more elements through the wall, a finer mesh along only, the
  Richardson extrapolation of the two finest (second order, which the table confirms) and each mesh's
  error against it, with run times.
* **Set-up checks** at the sweep's mesh: tube length, near incompressibility (bulk modulus), the cap's
  stiffness and the measuring window.

Writes to ``validation/out/`` (or ``--out``): ``fe_textile_study.json`` (every table) and
``fe_textile_bend_twist.png`` (bend and twist per length against pressure: FE markers, analytical lines,
one colour per theta). Prints the tables with their units.

Run: ``.venv/bin/python validation/fe_textile_study.py`` (about 8 minutes on 2 cores); ``--quick`` for
a coarse smoke run (theta = 0 and 10 deg, three pressures, no mesh study, under a minute).
"""

from __future__ import annotations

import argparse
import json
import math
import pathlib
import time
import warnings

import jax
import jax.numpy as jnp
import numpy as np

import softjax  # noqa: F401  (float64)
from softjax import textile as tx
from softjax.core import units
from softjax.fe import textile_fe as tfe

warnings.filterwarnings("ignore", message="Error writing persistent compilation cache")

WIDTH_MM = 11.019  # designs/glove.toml: the glove's chamber width
THETAS_DEG = (0.0, 10.0, 30.0)
P_SWEEP_KPA = tuple(float(p) for p in range(20, 241, 20))  # up to the glove's pressure limit
P_MESH_KPA = (100.0, 200.0)
MESH_THETA_DEG = 10.0
SWEEP_OPTS = tfe.TextileFEOptions(substeps=1)  # the default mesh, 24 x 36 x 1
MESHES = {  # label: (n_around, n_along, n_thick)
    "16x24x1": (16, 24, 1), "24x36x1": (24, 36, 1), "32x48x1": (32, 48, 1), "48x72x1": (48, 72, 1),
    "24x36x2": (24, 36, 2), "24x72x1": (24, 72, 1),
}
UNIFORM = ("16x24x1", "24x36x1", "32x48x1", "48x72x1")  # refined uniformly (h -> h/1.5 -> h/2 -> h/3)
SETUP = {  # label: options replaced in SWEEP_OPTS
    "default": {},  # L = 12 Ri, K = 5e3 (2 C), cap 20 (2 C), window 1/3 - 2/3
    "L = 8 Ri": dict(length_ratio=8.0, n_along=24),
    "L = 16 Ri": dict(length_ratio=16.0, n_along=48),
    "K = 1e3 (2 C)": dict(bulk_ratio=1e3),
    "K = 2e4 (2 C)": dict(bulk_ratio=2e4),
    "cap 5 (2 C)": dict(cap_ratio=5.0),
    "window 1/4-3/4": dict(measure=(0.25, 0.75)),
}
NON_UNIFORM = 0.02  # an FE state whose window halves differ by more than this (relative) is flagged


def params_for(theta_deg, width=WIDTH_MM):
    """The actuator with both knits' wale at ``theta_deg`` from the axis (the length does not matter)."""
    return tx.make_params(width=width, length=40.0, top_wale_angle=theta_deg, bottom_wale_angle=theta_deg)


_RAMP = jax.jit(tx.ramp, static_argnames="opts")


def analytical(theta_deg, p_kpa, definition):
    """The analytical side: softjax.textile states at ``p_kpa`` (kPa), dict of arrays (m,).

    bend, twist: ``psi_per_L`` and ``twist_per_L`` in deg/mm (per unit reference length); tau deg/mm
    (per unit deformed centre-line length); a = ri/Ri; ok; and the limit pressure p_crit_kpa (NaN when
    the traced volume path shows no maximum). States that are not ``ok`` (above P_crit) are NaN.
    """
    params = params_for(theta_deg)
    st, lp = _RAMP(params, jnp.asarray(units.kpa_to_mpa(np.asarray(p_kpa, float))),
                   opts=tx.Options(definition=definition))
    ok = np.asarray(st.ok)
    deg = lambda x: np.where(ok, np.degrees(np.asarray(x)), np.nan)  # noqa: E731
    return dict(bend=deg(st.psi_per_L), twist=deg(st.twist_per_L), tau=deg(st.tau),
                a=np.where(ok, np.asarray(st.ri_over_Ri), np.nan), ok=ok,
                p_crit_kpa=float(units.mpa_to_kpa(lp.load)) if bool(lp.found) else math.nan)


def fe(theta_deg, p_kpa, opts):
    """FE ramp at ``p_kpa`` (kPa): (dict of arrays (m,) in deg/mm, the TextileFEResult, seconds)."""
    t0 = time.perf_counter()
    r = tfe.solve_textile_ramp(params_for(theta_deg), np.asarray(units.kpa_to_mpa(np.asarray(p_kpa))), opts)
    dt = time.perf_counter() - t0
    rel = lambda s, v: np.abs(s) / np.maximum(np.abs(v), 1e-30)  # noqa: E731
    uniform = (rel(r.bend_spread, r.bend_per_L) < NON_UNIFORM) & (
        (rel(r.twist_spread, r.twist_per_L) < NON_UNIFORM) | (np.abs(r.twist_per_L) < 1e-9))
    return dict(bend=np.degrees(r.bend_per_L), twist=np.degrees(r.twist_per_L), tau=np.degrees(r.tau),
                a=r.ri_over_Ri, stretch=r.stretch, v_ratio=r.v_ratio, converged=r.converged,
                uniform=uniform & r.converged, bend_spread=np.degrees(r.bend_spread),
                twist_spread=np.degrees(r.twist_spread), iterations=r.iterations), r, dt


def _f(x, w=8, d=4):
    return f"{'-':>{w}}" if x is None or not np.isfinite(x) else f"{x:{w}.{d}f}"


def _pct(x, ref, w=7):
    if ref is None or not (np.isfinite(x) and np.isfinite(ref)) or ref == 0:
        return f"{'-':>{w}}"
    return f"{100 * (x / ref - 1):+{w}.1f}"


def sweep(thetas, p_kpa, opts):
    out = {}
    for th in thetas:
        res, r, dt = fe(th, p_kpa, opts)
        an = {d: analytical(th, p_kpa, d) for d in ("hoop", "energy")}
        out[th] = dict(fe=res, hoop=an["hoop"], energy=an["energy"], seconds=dt, n_dof=r.n_dof,
                       p_last_kpa=float(units.mpa_to_kpa(r.p_last)),
                       p_fail_kpa=float(units.mpa_to_kpa(r.p_fail)), stopped=r.stopped)
        mesh = f"{opts.n_around}x{opts.n_along}x{opts.n_thick}"
        print(f"\ntheta = {th:g} deg (both knits' wale; bottom stiff direction at {90 - th:g} deg, top at "
              f"{0.0 - th:g} deg from the hoop direction); FE {mesh} mesh, {r.n_dof} dof, {dt:.0f} s")
        print("  P (kPa) | bend per length psi/L (deg/mm)          | twist per length (deg/mm)          "
              "| ri/Ri                    | FE")
        print("          |       FE     hoop   energy  FE/hoop  |       FE     hoop   energy  FE/hoop "
              "|     FE    hoop  energy   | uniform")
        for k, pk in enumerate(p_kpa):
            if not res["converged"][k] and not np.any(an["hoop"]["ok"][k:]):
                continue
            h, e = an["hoop"], an["energy"]
            print(f"  {pk:7.0f} | {_f(res['bend'][k])} {_f(h['bend'][k])} {_f(e['bend'][k])} "
                  f"{_pct(res['bend'][k], h['bend'][k])} % | {_f(res['twist'][k])} {_f(h['twist'][k])} "
                  f"{_f(e['twist'][k])} {_pct(res['twist'][k], h['twist'][k])} % | {_f(res['a'][k], 6, 3)} "
                  f"{_f(h['a'][k], 6, 3)} {_f(e['a'][k], 6, 3)}    | "
                  f"{'yes' if res['uniform'][k] else ('no' if res['converged'][k] else 'no state')}")
        lim = (f"FE: no state above {out[th]['p_last_kpa']:.1f} kPa (tried {out[th]['p_fail_kpa']:.1f} kPa)"
               if r.stopped else f"FE: states up to {out[th]['p_last_kpa']:.0f} kPa")
        print(f"  limit: {lim}; analytical P_crit hoop {_f(an['hoop']['p_crit_kpa'], 6, 1)} kPa, energy "
              f"{_f(an['energy']['p_crit_kpa'], 6, 1)} kPa ('-': no maximum on the traced volume path)")
    return out


def mesh_study(theta, p_kpa, base):
    rows = {}
    print(f"\nmesh convergence, theta = {theta:g} deg (bend and twist per length in deg/mm)")
    print("  mesh (round x along x wall) |   dof | time (s) | " + " | ".join(
        f"bend {p:g} kPa  twist {p:g} kPa  ri/Ri" for p in p_kpa))
    for label, (na, nz, nt) in MESHES.items():
        res, r, dt = fe(theta, p_kpa, base._replace(n_around=na, n_along=nz, n_thick=nt))
        rows[label] = dict(n_around=na, n_along=nz, n_thick=nt, n_dof=r.n_dof, seconds=dt,
                           bend=res["bend"], twist=res["twist"], a=res["a"], converged=res["converged"])
        print(f"  {label:>27} | {r.n_dof:5d} | {dt:8.1f} | " + " | ".join(
            f"{_f(res['bend'][k], 10, 5)}  {_f(res['twist'][k], 10, 5)}  {_f(res['a'][k], 7, 4)}"
            for k in range(len(p_kpa))), flush=True)
    # Richardson extrapolation of the two finest uniform meshes, element size h ~ 1/n_around
    (la, ra), (lb, rb) = [(k, rows[k]) for k in UNIFORM[-2:]]
    ha, hb = 1.0 / ra["n_around"], 1.0 / rb["n_around"]
    ext = {q: rb[q] + (rb[q] - ra[q]) * hb**2 / (ha**2 - hb**2) for q in ("bend", "twist", "a")}
    # observed order from the three finest uniform meshes (where the differences allow it)
    r1, r2, r3 = (rows[k] for k in UNIFORM[-3:])
    n1, n2, n3 = (rw["n_around"] for rw in (r1, r2, r3))
    order = []
    for k in range(len(p_kpa)):
        d12, d23 = r2["bend"][k] - r1["bend"][k], r3["bend"][k] - r2["bend"][k]
        ratio = d12 / d23 if d23 != 0 else math.nan
        # d12/d23 = (n1^-p - n2^-p)/(n2^-p - n3^-p): solve for p by bisection
        lo, hi = 0.2, 6.0

        def f(p, ratio=ratio):
            return (n1**-p - n2**-p) / (n2**-p - n3**-p) - ratio

        if np.isfinite(ratio) and f(lo) * f(hi) < 0:
            for _ in range(60):
                mid = 0.5 * (lo + hi)
                lo, hi = (mid, hi) if f(lo) * f(mid) > 0 else (lo, mid)
            order.append(0.5 * (lo + hi))
        else:
            order.append(math.nan)
    print(f"  {'Richardson (' + la + ', ' + lb + ')':>27} |       |          | " + " | ".join(
        f"{_f(ext['bend'][k], 10, 5)}  {_f(ext['twist'][k], 10, 5)}  {_f(ext['a'][k], 7, 4)}"
        for k in range(len(p_kpa))))
    print("  error of each mesh against the extrapolation (%):")
    for label, rw in rows.items():
        print(f"  {label:>27} | " + " | ".join(
            f"bend {_pct(rw['bend'][k], ext['bend'][k])}  twist {_pct(rw['twist'][k], ext['twist'][k])}  "
            f"ri/Ri {_pct(rw['a'][k], ext['a'][k])}" for k in range(len(p_kpa))))
    print("  observed order of convergence of the bend (uniform refinement, three finest): "
          + ", ".join(f"{o:.2f} at {p:g} kPa" for o, p in zip(order, p_kpa)))
    return dict(rows=rows, richardson=dict(meshes=[la, lb], **ext), observed_order=order, pressures_kpa=p_kpa)


def setup_checks(theta, p_kpa, base):
    rows = {}
    print(f"\nset-up checks, theta = {theta:g} deg, {base.n_around}x{base.n_along}x{base.n_thick} elements; "
          "default: L = 12 Ri, K = 5e3, cap 20, window Z/L in [1/3, 2/3] (K and the cap's shear modulus in "
          "units of 2 C of the bottom textile)")
    ref = None
    for label, kw in SETUP.items():
        res, r, dt = fe(theta, p_kpa, base._replace(**kw))
        rows[label] = dict(options=kw, seconds=dt, bend=res["bend"], twist=res["twist"], a=res["a"],
                           bend_spread=res["bend_spread"], twist_spread=res["twist_spread"])
        ref = rows[label] if ref is None else ref
        print(f"  {label:>14} | {dt:6.1f} s | " + " | ".join(
            f"{p:g} kPa: bend {_f(res['bend'][k], 8, 5)} ({_pct(res['bend'][k], ref['bend'][k], 5)} %) "
            f"twist {_f(res['twist'][k], 8, 5)} ({_pct(res['twist'][k], ref['twist'][k], 5)} %)"
            for k, p in enumerate(p_kpa)), flush=True)
    return rows


def plot(path, sweep_out, p_kpa):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(2, 2, figsize=(11.0, 7.6), sharex=True, constrained_layout=True,
                             gridspec_kw=dict(height_ratios=(2.0, 1.0)))
    colours = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    p = np.asarray(p_kpa)
    pf = np.linspace(0.0, p.max(), 97)
    for c, (th, res) in zip(colours, sweep_out.items()):
        fine = {d: analytical(th, pf, d) for d in ("hoop", "energy")}
        fe_res = res["fe"]
        good = fe_res["converged"] & fe_res["uniform"]
        odd = fe_res["converged"] & ~fe_res["uniform"]
        for col, q in enumerate(("bend", "twist")):
            ax = axes[0, col]
            ax.plot(pf, fine["hoop"][q], "-", color=c, lw=1.6, label=f"θ = {th:g}°: analytical, hoop")
            ax.plot(pf, fine["energy"][q], "--", color=c, lw=1.1, label=f"θ = {th:g}°: analytical, energy")
            ax.plot(p[good], fe_res[q][good], "o", color=c, ms=5, label=f"θ = {th:g}°: FE (FElupe)")
            if np.any(odd):
                ax.plot(p[odd], fe_res[q][odd], "o", mfc="none", color=c, ms=6)
            if q == "twist" and th == 0.0:
                continue  # no twist: no ratio
            ax = axes[1, col]
            for ref, ls in (("hoop", "-o"), ("energy", "--s")):
                ratio = fe_res[q] / res[ref][q]
                ax.plot(p[good], ratio[good], ls, color=c, ms=3.5, lw=1.0,
                        label=f"θ = {th:g}°: FE / {ref}")
    axes[0, 0].set_ylabel("bend per length ψ/L (deg/mm)")
    axes[0, 1].set_ylabel("twist per length (deg/mm, right-handed +)")
    axes[1, 0].set_ylabel("FE / analytical bend")
    axes[1, 1].set_ylabel("FE / analytical twist")
    for ax in axes[1]:
        ax.axhline(1.0, color="0.5", lw=0.8)
        ax.set_xlabel("pressure P (kPa)")
        ax.legend(fontsize=6.5, ncol=2)
    for ax in axes.ravel():
        ax.grid(alpha=0.3)
    axes[0, 0].legend(fontsize=7, loc="upper left")
    fig.suptitle(f"Textile actuator, W = {WIDTH_MM} mm, both knits' wale at θ to the axis: FE (middle third "
                 f"of a 12 Ri tube; open markers: not uniform there) vs softjax.textile", fontsize=9)
    fig.savefig(path, dpi=130)


def _jsonable(x):
    if isinstance(x, dict):
        return {str(k): _jsonable(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_jsonable(v) for v in x]
    if isinstance(x, np.ndarray):
        return [_jsonable(v) for v in x.tolist()]
    if isinstance(x, (bool, np.bool_)):
        return bool(x)
    if isinstance(x, (int, np.integer)):
        return int(x)
    if isinstance(x, (float, np.floating)):
        return float(x) if np.isfinite(x) else None
    return x


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default=str(pathlib.Path(__file__).resolve().parent / "out"))
    ap.add_argument("--quick", action="store_true",
                    help="coarse mesh, theta = 0 and 10 deg, three pressures, no mesh study or set-up checks")
    a = ap.parse_args(argv)
    out = pathlib.Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    thetas, p_kpa, opts = THETAS_DEG, P_SWEEP_KPA, SWEEP_OPTS
    if a.quick:
        thetas, p_kpa, opts = (0.0, 10.0), (40.0, 80.0, 120.0), SWEEP_OPTS._replace(n_around=16, n_along=24)
    print(f"textile actuator W = {WIDTH_MM} mm (Ri = {WIDTH_MM / math.pi:.3f} mm), T = 0.6 mm; FE tube "
          f"L = {opts.length_ratio:g} Ri, clamped at Z = 0, capped at Z = L, read on Z/L in "
          f"[{opts.measure[0]:.3g}, {opts.measure[1]:.3g}]; per unit reference length")
    result = dict(width_mm=WIDTH_MM, thickness_mm=0.6, pressures_kpa=p_kpa,
                  fe_options=opts._asdict(), sweep=sweep(thetas, p_kpa, opts))
    if not a.quick:
        result["mesh"] = mesh_study(MESH_THETA_DEG, P_MESH_KPA, SWEEP_OPTS)
        result["setup"] = setup_checks(MESH_THETA_DEG, P_MESH_KPA, SWEEP_OPTS)
    plot(out / "fe_textile_bend_twist.png", result["sweep"], p_kpa)
    result["seconds"] = time.perf_counter() - t0
    (out / "fe_textile_study.json").write_text(json.dumps(_jsonable(result), indent=1))
    print(f"\n{result['seconds']:.0f} s; wrote fe_textile_study.json, fe_textile_bend_twist.png to {out}")


if __name__ == "__main__":
    main()
