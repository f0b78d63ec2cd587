"""Validity study of the analytical fibre-reinforced tube against the FElupe model (softjax.fe).

Symmetric +-alpha tubes (Dragon Skin 10, Kevlar, thesis fibre layer), fibre angle x wall-thickness ratio
x pressure. Writes to ``validation/out/`` (or ``--out``):

* ``fe_tube_study.csv``: one row per (alpha, wall/Ri, P): analytical and FE lambda_z and ri, their
  relative differences, the flags;
* ``fe_tube_map.png``: log10 of the relative difference per pressure, hatched where either side did
  not give a state (analytical not ``ok``, or FE not converged);
* ``fe_tube_mesh.csv``: mesh convergence (four meshes, three refinements), bulk-modulus and
  fibre-layer-thickness checks at the thesis geometry.

Relative differences (so that they stay finite near the magic angle where lambda_z - 1 -> 0):
d_lambda = |lz_FE - lz_an| / e and d_ri = |ri_FE - ri_an| / (Ri e), with the deformation magnitude
e = max(|lz_an - 1|, |ri_an/Ri - 1|) (ri - Ri alone crosses zero for near-hoop fibres). The columns
``*_thick`` compare FE with the analytical tube given the FE's own (thick, equivalent) fibre layer:
what is left there is the FE discretisation and compressibility error.

Run: ``.venv/bin/python validation/fe_tube_study.py`` (about three minutes on one core); ``--quick``
for a 3 x 2 x 2 smoke run.
"""

from __future__ import annotations

import argparse
import csv
import pathlib
import time
import warnings

import numpy as np

import softjax  # noqa: F401  (float64)
from softjax import tube
from softjax.core import units
from softjax.fe import tube_fe

warnings.filterwarnings("ignore", message="Error writing persistent compilation cache")

ALPHAS = (10.0, 20.0, 30.0, 35.0, 40.0, 50.0, 60.0, 70.0, 80.0)  # deg from the hoop direction
WALL_RATIOS = (0.1, 0.2, 0.315, 0.5, 1.0)  # wall / Ri; 0.315 = the thesis tube (2 mm / 6.35 mm)
PRESSURES_KPA = (5.0, 10.0, 20.0, 40.0)
RI = 6.35


def differences(lz_fe, ri_fe, lz_an, ri_an, Ri):
    """(d_lambda, d_ri), see the module docstring."""
    scale = np.maximum(np.abs(lz_an - 1.0), np.abs(ri_an / Ri - 1.0))
    return np.abs(lz_fe - lz_an) / scale, np.abs(ri_fe - ri_an) / (Ri * scale)


def compare(params, p_kpa, opts=tube_fe.FEOptions()):
    """Analytical and FE ramps at the pressures p_kpa (kPa); dict of arrays (m,).

    p_max_kpa: the analytical limit pressure when limit_found, else the largest pressure its limit
    search reached (ri up to 4 Ri); states above it are not ``ok``.
    """
    p = np.asarray(units.kpa_to_mpa(np.asarray(p_kpa, float)))
    st, lp = tube.ramp(params, p)
    fe = tube_fe.solve_ramp(params, p, opts)
    lz_an, ri_an = np.asarray(st.lambda_z), np.asarray(st.ri)
    d_l, d_r = differences(fe.lambda_z, fe.ri, lz_an, ri_an, params.Ri)
    both = np.asarray(st.ok) & fe.converged
    s2, _ = tube.ramp(tube_fe.thick_layer_params(params, opts.layer), p)
    scale = np.maximum(np.abs(lz_an - 1.0), np.abs(ri_an / params.Ri - 1.0))
    d_lt = np.abs(fe.lambda_z - np.asarray(s2.lambda_z)) / scale
    d_rt = np.abs(fe.ri - np.asarray(s2.ri)) / (params.Ri * scale)
    return dict(lz_an=lz_an, ri_an=ri_an, ok_an=np.asarray(st.ok), lz_fe=fe.lambda_z, ri_fe=fe.ri,
                conv_fe=fe.converged, d_lambda=np.where(both, d_l, np.nan), d_ri=np.where(both, d_r, np.nan),
                d_lambda_thick=np.where(both, d_lt, np.nan), d_ri_thick=np.where(both, d_rt, np.nan),
                p_max_kpa=np.full(p.shape, float(units.mpa_to_kpa(lp.load))),
                limit_found=np.full(p.shape, bool(lp.found)))


def study(alphas, ratios, pressures):
    rows = []
    for a in alphas:
        for w in ratios:
            params = tube.make_params(alpha_deg=(a, -a), Ri=RI, wall=w * RI)
            t0 = time.perf_counter()
            r = compare(params, pressures)
            print(f"alpha {a:4.0f}  wall/Ri {w:5.3f}  {time.perf_counter() - t0:5.1f} s  "
                  f"d_lambda {np.round(r['d_lambda'], 5)}  d_ri {np.round(r['d_ri'], 5)}  "
                  f"FE conv {r['conv_fe'].astype(int)} an ok {r['ok_an'].astype(int)}", flush=True)
            for k, pk in enumerate(pressures):
                rows.append(dict(alpha_deg=a, wall_over_Ri=w, P_kPa=pk, **{n: v[k] for n, v in r.items()}))
    return rows


def mesh_checks(alpha=40.0, p_kpa=40.0):
    """Mesh refinement (n_wall 4, 8, 16, 32), bulk modulus and fibre-layer thickness at the thesis tube."""
    params = tube.make_params(alpha_deg=(alpha, -alpha))
    p = float(units.kpa_to_mpa(p_kpa))
    st = tube.solve(params, p)
    lz_an, ri_an = float(st.lambda_z), float(st.ri)
    rows = []

    def add(kind, value, opts, ref_params=None):
        fe = tube_fe.solve_ramp(params, [p / 2, p], opts)
        d_l, d_r = differences(fe.lambda_z[-1], fe.ri[-1], lz_an, ri_an, params.Ri)
        row = dict(check=kind, value=value, lambda_z=fe.lambda_z[-1], ri=fe.ri[-1],
                   converged=fe.converged[-1], d_lambda=d_l, d_ri=d_r)
        if ref_params is not None:  # the analytical tube with the same thick layer
            s2 = tube.solve(ref_params, p)
            row["d_lambda_an_thick"], row["d_ri_an_thick"] = differences(float(s2.lambda_z), float(s2.ri),
                                                                         lz_an, ri_an, params.Ri)
        rows.append(row)
        print(row, flush=True)

    base = tube_fe.FEOptions()
    for n in (4, 8, 16, 32):
        add("n_wall", n, base._replace(n_wall=n))
    for k in (1e3, 1e4, 1e5):
        add("bulk_ratio", k, base._replace(bulk_ratio=k))
    for t in (0.02, 0.01, 0.005):
        add("layer_mm", t, base._replace(layer=t), tube_fe.thick_layer_params(params, t))
    rows.append(dict(check="analytical", value=0, lambda_z=lz_an, ri=ri_an, converged=bool(st.ok)))
    return rows


def write_csv(path, rows):
    keys = list(dict.fromkeys(k for r in rows for k in r))
    with open(path, "w", newline="") as fh:
        w = csv.DictWriter(fh, keys)
        w.writeheader()
        for r in rows:
            w.writerow({k: (f"{v:.10g}" if isinstance(v, float | np.floating) else v) for k, v in r.items()})


def plot_map(path, rows, alphas, ratios, pressures):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, len(pressures), figsize=(3.3 * len(pressures) + 1.2, 3.6), sharey=True,
                             constrained_layout=True)
    axes = np.atleast_1d(axes)
    for ax, pk in zip(axes, pressures):
        z = np.full((len(ratios), len(alphas)), np.nan)
        for r in rows:
            if r["P_kPa"] == pk:
                i, j = ratios.index(r["wall_over_Ri"]), alphas.index(r["alpha_deg"])
                z[i, j] = np.nanmax([r["d_lambda"], r["d_ri"]]) if np.isfinite(r["d_lambda"]) else np.nan
        x, y = np.arange(len(alphas) + 1) - 0.5, np.arange(len(ratios) + 1) - 0.5
        for i in range(len(ratios)):
            for j in range(len(alphas)):
                if np.isnan(z[i, j]):
                    ax.add_patch(plt.Rectangle((j - 0.5, i - 0.5), 1, 1, fill=False, hatch="///",
                                               edgecolor="0.45", lw=0))
        im = ax.pcolormesh(x, y, np.log10(np.ma.masked_invalid(z)), cmap="viridis", vmin=-5, vmax=-2,
                           shading="flat")
        ax.set_xticks(range(len(alphas)), [f"{a:g}" for a in alphas], fontsize=7)
        ax.set_yticks(range(len(ratios)), [f"{w:g}" for w in ratios])
        ax.set_title(f"P = {pk:g} kPa")
        ax.set_xlabel("fibre angle alpha (deg from hoop)")
    axes[0].set_ylabel("wall / Ri")
    fig.colorbar(im, ax=axes, label="log10 max(d_lambda, d_ri)")
    fig.suptitle("FElupe vs analytical tube (Dragon Skin 10, +-alpha Kevlar); hatched: no state on one side",
                 fontsize=9)
    fig.savefig(path, dpi=130)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default=str(pathlib.Path(__file__).resolve().parent / "out"))
    ap.add_argument("--quick", action="store_true", help="3 angles x 2 walls x 2 pressures, no mesh checks")
    a = ap.parse_args(argv)
    out = pathlib.Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    alphas, ratios, pressures = ALPHAS, WALL_RATIOS, PRESSURES_KPA
    if a.quick:
        alphas, ratios, pressures = (20.0, 40.0, 60.0), (0.2, 0.5), (10.0, 20.0)
    t0 = time.perf_counter()
    rows = study(alphas, ratios, pressures)
    write_csv(out / "fe_tube_study.csv", rows)
    plot_map(out / "fe_tube_map.png", rows, list(alphas), list(ratios), list(pressures))
    if not a.quick:
        write_csv(out / "fe_tube_mesh.csv", mesh_checks())
    d = np.array([np.nanmax([r["d_lambda"], r["d_ri"]]) for r in rows if np.isfinite(r["d_lambda"])])
    dt = np.array([np.nanmax([r["d_lambda_thick"], r["d_ri_thick"]])
                   for r in rows if np.isfinite(r["d_lambda"])])
    print(f"{len(d)} of {len(rows)} points compared; max rel. difference {d.max():.2e}, median "
          f"{np.median(d):.2e} (FE vs the same thick-layer energy: max {dt.max():.2e}, median "
          f"{np.median(dt):.2e}); {time.perf_counter() - t0:.0f} s; written to {out}")


if __name__ == "__main__":
    main()
