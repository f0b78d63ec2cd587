"""States no real actuator reaches are infeasible: a segment counts only when its model state is ``ok``
(converged, stable, physically admissible, below its limit pressure; softjax.core.contract).

Cases that used to count as feasible: the index finger with its pressure bound raised to 3000 kPa
(tube segments far past their limit pressures, bending segments compressed through zero stretch at
tens of deg/mm), and a thumb's twisting segment at 200 kPa, past its limit point (a negative line
length).
"""

import dataclasses
from pathlib import Path

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from softjax.actuator import designfile
from softjax.actuator.problem import PENALTY, Problem
from softjax.actuator.segments import ElastomerModels
from softjax.core import units

ROOT = Path(__file__).resolve().parents[1]


def _published_x(pb, pressures_kpa):
    segs = {s.name: s for s in pb.actuator.segments}
    x = []
    for v in pb.variables:
        if v.kind == "pressure":
            x.append(float(units.kpa_to_mpa(pressures_kpa[v.config])))
            continue
        s = segs[v.name[v.name.index("[") + 1 : -1]]
        a = float(units.deg_to_rad(s.published_alpha_deg))
        x.append(a if v.kind == "alpha" else s.published_length_mm)
    return jnp.asarray(x)


@pytest.fixture(scope="module")
def models():
    df = designfile.load(ROOT / "designs" / "index_finger.toml")
    return df, ElastomerModels(df.actuator.materials)


def test_segments_at_pressures_no_actuator_reaches_are_not_ok(models):
    df, m = models
    respond = jax.jit(m.respond, static_argnums=0)
    limit = jax.jit(m.limit_pressure, static_argnums=0)
    a5 = units.deg_to_rad(5.0)
    # a one-family twisting tube at 5 deg: fine at 40 kPa; at 200 kPa it is past its limit point, where
    # the old code returned lambda_z < 0 (a negative line length) as feasible
    assert bool(respond("twisting", a5, 0.04).feasible)
    assert 0.04 < float(limit("twisting", a5)) < 0.2
    assert not bool(respond("twisting", a5, 0.2).feasible)
    # extending +-40 / +-50 deg tubes: answers at 80 kPa, past their limit pressures at 3000 kPa
    for a in (40.0, 50.0):
        alpha = units.deg_to_rad(a)
        assert bool(respond("extending", alpha, 0.08).feasible)
        assert not bool(respond("extending", alpha, 3.0).feasible)
    # bending at +-5 deg: every state counted feasible has every axial stretch positive, 1 + kappa d > 0
    # with d = Ri cos(phi_bar) - (Ro + fibre layer) at the most compressed point (docs/physics.md
    # section 3): no state compressed through zero stretch counts, however high the pressure
    mat = df.actuator.materials
    ro_fibre = mat.Ri_mm + mat.wall_mm + mat.fibre_layer_mm
    d_min = mat.Ri_mm * np.cos(units.deg_to_rad(mat.phi_bar_deg)) - ro_fibre
    assert bool(respond("bending", a5, 0.08).feasible)
    for P in (0.08, 0.5, 3.0, 10.0):
        st = respond("bending", a5, P)
        assert not bool(st.feasible) or 1.0 + float(st.kappa) * d_min > 0.0, (P, st)


def test_index_finger_with_a_3000_kpa_bound_is_infeasible_at_high_pressure(models):
    df, m = models
    pb0 = df.problem(m)
    pb = Problem(pb0.actuator, pb0.targets, dataclasses.replace(df.bounds, pressure_kpa=(0.0, 3000.0)),
                 pb0.weights, pb0.objective, m)
    assert pb.variables[-1].hi == pytest.approx(3.0)  # MPa
    P = (20.0, 40.0, 60.0, 3000.0)
    ev = jax.jit(pb.evaluate)(_published_x(pb, P))
    feas = np.asarray(ev.feasible)  # (configuration, segment)
    assert feas[:3].all()  # the published design at 20-60 kPa: every segment ok
    ext = np.array([k == "extending" for k in pb.actuator.kinds])
    assert not feas[3][ext].any()  # every extending segment at 3000 kPa is past its limit: not ok
    r = np.asarray(ev.residuals).reshape(4, -1)
    np.testing.assert_allclose(r[3], PENALTY * (1.0 + 3000.0 / 3000.0), rtol=1e-12)  # infeasible: penalty
    # the others are real residuals: the bends of the published design (deg, to the targets' rounding);
    # the link lengths are off only through the extending lengths fitted over all four configurations
    assert np.all(np.abs(r[:3, 4:]) < 0.05)
    assert np.all(np.abs(r[:3, :4]) < PENALTY / 10)
