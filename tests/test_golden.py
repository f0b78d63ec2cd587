"""Every number the pre-refactor code produced is unchanged (issue 11).

``tests/data/golden_v0.json`` was written by the code before the model contract was introduced
(same inputs, the old API); here the same states come from the new API and must agree to 1e-10
relative (the root solves converge to a residual of 1e-10 and are polished; observed agreement is
~1e-13). Masked map cells must be masked in both.
"""

from __future__ import annotations

import json
import pathlib

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from softjax import bending, maps, textile, tube

GOLD = json.loads((pathlib.Path(__file__).parent / "data" / "golden_v0.json").read_text())
RTOL, ATOL = 1e-10, 1e-13


def close(a, b, rtol=RTOL, atol=ATOL):
    a = np.array(a, dtype=float)
    flat = np.ravel(np.array(b, dtype=object))
    b = np.array([np.nan if v is None else v for v in flat], float).reshape(a.shape)
    np.testing.assert_allclose(a, b, rtol=rtol, atol=atol, equal_nan=True)


TUBE_CASES = [("pm40_free_20", (40, -40), "free", None, 20.0), ("s30_free_20", (30,), "free", None, 20.0),
              ("pm40_bext_20", (40, -40), "blocked_extension", 1.0, 20.0),
              ("pm25_bext_20", (25, -25), "blocked_extension", 1.0, 20.0),
              ("s30_btw_20", (30,), "blocked_twist", 0.0, 20.0), ("s40_free_15", (40,), "free", None, 15.0)]


@pytest.mark.parametrize("name,alpha,mode,c,P", TUBE_CASES, ids=[c[0] for c in TUBE_CASES])
def test_tube_states(name, alpha, mode, c, P):
    r = tube.state(tube.make_params(alpha), P, opts=tube.Options(mode=mode), constraint=c)
    close([r.lambda_z, r.ri_mm, r.ro_mm, r.tau_rad_per_mm, r.force_n, r.torque_n_mm], GOLD["tube_" + name])


def test_tube_limits_and_ramp():
    lp = tube.limit_pressure(tube.make_params((30,)))
    close([lp.load, lp.control], GOLD["tube_limit_s30"], rtol=1e-9)
    lp = tube.limit_pressure(tube.make_params((40, -40)))
    close([lp.load, lp.control], GOLD["tube_limit_pm40"][:2], rtol=1e-9)
    assert bool(lp.found) is GOLD["tube_limit_pm40"][2]
    st, _ = tube.ramp(tube.make_params((40, -40), elastomer="Smooth-Sil 950"), jnp.linspace(0, 0.08, 9))
    close(np.concatenate([np.asarray(st.lambda_z), np.asarray(st.ri)]), GOLD["tube_ramp_pm40_ss"])


def test_bending_states():
    bp = bending.make_params()
    close(bending.curvature(bp, [10.0, 30.0, 60.0]).kappa_rad_per_mm, GOLD["bend_kappa"])
    close([bending.pressure_of_curvature(bp, k) for k in (0.01, 0.05, 0.1)], GOLD["bend_p_of_k"])
    bp2 = bending.make_params((20, -20), mu_limited_kpa=85, mu_extensible_kpa=680)
    close(bending.curvature(bp2, [20.0, 50.0]).kappa_rad_per_mm, GOLD["bend_kappa_two"])


@pytest.mark.parametrize("W", [10.0, 20.0, 30.0])
def test_textile_states_and_ballooning(W):
    tp = textile.make_params(width=W)
    s = textile.state(tp, 80.0)
    rho = s.rho_mm if np.isfinite(s.rho_mm) else 0.0
    close([rho, s.ri_mm, s.l_t_mm, s.k, s.psi_deg, s.p_hoop_kpa, s.p_energy_kpa], GOLD[f"textile_W{W:g}"],
          rtol=1e-9)
    crit = [textile.critical_pressure_kpa(tp, d) for d in ("hoop", "energy")]
    close(crit, GOLD[f"textile_crit_W{W:g}"], rtol=1e-9)


def test_textile_energy_definition():
    s = textile.state(textile.make_params(width=20.0), 60.0, opts=textile.Options(definition="energy"))
    close([s.ri_mm, s.l_t_mm, s.k, s.psi_deg, s.p_hoop_kpa, s.p_energy_kpa], GOLD["textile_W20_energy60"],
          rtol=1e-9)


def test_maps_cells_and_masks():
    r = maps.extension_map(np.linspace(10, 80, 8), np.linspace(0, 60, 7), progress=False)
    old = np.array([[np.nan if v is None else v for v in row] for row in GOLD["map_extension_lz"]])
    new = r.outputs["lambda_z"]
    # the one intended change: +-80 deg at 40 and 50 kPa swelled past ri = 4 Ri (outside the range the
    # limit search covers) and used to be shown; they are now masked as inadmissible, nothing else moved
    extra = np.isnan(new) & ~np.isnan(old)
    assert [tuple(i) for i in np.argwhere(extra)] == [(7, 4), (7, 5)]
    assert np.all(r.inadmissible[extra])
    close(np.where(extra, np.nan, new), np.where(extra, np.nan, old), rtol=1e-9)
    r = maps.twist_map(np.linspace(10, 80, 8), np.linspace(0, 60, 7), progress=False)
    close(r.outputs["tau"], GOLD["map_twist_tau"], rtol=1e-9, atol=1e-12)
    close(r.limit_curve, GOLD["map_twist_limit"], rtol=1e-9)


def test_design_residuals_at_the_source_start():
    from softjax.actuator.designfile import load
    from softjax.actuator.segments import ElastomerModels

    df = load("designs/index_finger.toml")
    pb = df.problem(ElastomerModels(df.actuator.materials), "default", None, None)
    ev = jax.jit(pb.evaluate)(jnp.asarray(pb.x0_source()))
    close(ev.residuals, GOLD["design_index_x0_residuals"], rtol=1e-9, atol=1e-10)
