"""FElupe cross-check of the analytical tube (softjax.fe); the FE tests run only with the ``fe`` extra.

Small cases (coarse meshes, two or three pressures): the FE tube against the analytical tube, mesh
convergence, the equivalent thick fibre layer, the validity rule.
"""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest

import softjax  # noqa: F401
from softjax import tube
from softjax.core import units
from softjax.fe import STUDY, validity

P_KPA = np.array([10.0, 20.0, 40.0])
NO_LIMIT = tube.Options(check_limit=False)  # far below the limit pressures here; one compiled ramp


def _rel(lz_fe, ri_fe, lz_an, ri_an, Ri):
    scale = np.maximum(np.abs(lz_an - 1.0), np.abs(ri_an / Ri - 1.0))
    return np.abs(lz_fe - lz_an) / scale, np.abs(ri_fe - ri_an) / (Ri * scale)


@pytest.fixture(scope="module")
def fe():
    pytest.importorskip("felupe")
    pytest.importorskip("tensortrax")  # felupe.constitution.jax needs it (felupe[autodiff])
    warnings.filterwarnings("ignore", message="Error writing persistent compilation cache")
    from softjax.fe import tube_fe

    return tube_fe


def test_thick_layer_keeps_modulus_times_volume():
    from softjax.fe.tube_fe import layer_weights, thick_layer_params

    p = tube.make_params(alpha_deg=(40.0, -40.0))
    rm = p.Ri + p.wall

    def fractions(q):
        vl = math.pi * ((rm + q.fibre_layer) ** 2 - rm ** 2)
        vk = q.density * math.pi * q.r_f ** 2
        return vl / (vl + 2 * vk), vk / (vl + 2 * vk), vl

    c1, c2, vl = fractions(p)
    for t in (0.002, 0.05):
        q = thick_layer_params(p, t)
        d1, d2, vlt = fractions(q)
        assert d1 * vlt == pytest.approx(c1 * vl, rel=1e-12)  # matrix: mu x volume kept
        assert d2 * q.E * vlt == pytest.approx(c2 * p.E * vl, rel=1e-12)  # fibre: E x volume kept
        wm, wf = layer_weights(p, t)
        assert (wm, wf) == pytest.approx((d1, d2 * q.E), rel=1e-12)
    same = thick_layer_params(p, p.fibre_layer)
    assert (same.E, same.density) == pytest.approx((p.E, p.density), rel=1e-12)


def test_thick_layer_barely_changes_analytical_tube():
    """The FE's 5 um fibre layer (instead of 0.89 um) moves the analytical lambda_z - 1 by < 0.1 % and
    ri - Ri by < 0.5 %; the effect is linear in the thickness (halving t halves it)."""
    from softjax.fe.tube_fe import thick_layer_params

    p = tube.make_params(alpha_deg=(30.0, -30.0))
    pr = units.kpa_to_mpa(P_KPA)
    st, _ = tube.ramp(p, pr, opts=NO_LIMIT)
    d = []
    for t in (0.01, 0.005):
        s2, _ = tube.ramp(thick_layer_params(p, t), pr, opts=NO_LIMIT)
        d.append(_rel(np.asarray(s2.lambda_z), np.asarray(s2.ri), np.asarray(st.lambda_z), np.asarray(st.ri),
                      p.Ri))
    assert np.all(d[1][0] < 1e-3) and np.all(d[1][1] < 5e-3)
    assert np.all(d[1][1] < 0.6 * d[0][1])


def test_fe_agrees_with_analytical_tube(fe):
    """Thesis tube, +-40 deg, coarse mesh: FE within STUDY accuracy of the analytical tube, and within
    2e-3 of the analytical tube with the FE's own (thick) fibre layer: the same energy."""
    p = tube.make_params(alpha_deg=(40.0, -40.0))
    pr = np.asarray(units.kpa_to_mpa(P_KPA))
    r = fe.solve_ramp(p, pr, fe.FEOptions(n_wall=4))
    assert r.converged.all()
    st, _ = tube.ramp(p, pr, opts=NO_LIMIT)
    assert np.asarray(st.ok).all()
    d_l, d_r = _rel(r.lambda_z, r.ri, np.asarray(st.lambda_z), np.asarray(st.ri), p.Ri)
    assert np.all(d_l < STUDY["accuracy"]) and np.all(d_r < STUDY["accuracy"])
    s2, _ = tube.ramp(fe.thick_layer_params(p, fe.FEOptions().layer), pr, opts=NO_LIMIT)
    d_l, d_r = _rel(r.lambda_z, r.ri, np.asarray(s2.lambda_z), np.asarray(s2.ri), p.Ri)
    assert np.all(d_l < 2e-3) and np.all(d_r < 2e-3)
    assert np.all(np.diff(r.ri) > 0) and np.all(r.ro > r.ri)


def test_fe_mesh_convergence_and_rest_state(fe):
    """Refining the wall mesh (2, 4, 8 elements) changes lambda_z and ri less each time; P = 0 is the
    undeformed state; a non-symmetric fibre set is refused."""
    p = tube.make_params(alpha_deg=(60.0, -60.0), wall=3.0)
    pr = float(units.kpa_to_mpa(20.0))
    res = [fe.solve_ramp(p, [0.0, pr], fe.FEOptions(n_wall=n)) for n in (2, 4, 8)]
    assert all(r.converged.all() for r in res)
    lz = np.array([r.lambda_z[-1] for r in res])
    ri = np.array([r.ri[-1] for r in res])
    assert abs(lz[2] - lz[1]) < abs(lz[1] - lz[0]) and abs(ri[2] - ri[1]) < abs(ri[1] - ri[0])
    assert lz[-1] < 1.0  # above the magic angle: the tube shortens
    assert res[0].lambda_z[0] == 1.0 and res[0].ri[0] == p.Ri
    with pytest.raises(ValueError, match="symmetric"):
        fe.solve_ramp(tube.make_params(alpha_deg=(40.0,)), [pr])
    with pytest.raises(ValueError, match="ascending"):
        fe.solve_ramp(p, [pr, 0.0])


def test_validity_rule():
    ok = tube.make_params(alpha_deg=(40.0, -40.0))
    assert validity(ok) == ("fe-verified", None)
    assert validity(ok, pressure=float(units.kpa_to_mpa(30.0)))[0] == "fe-verified"
    region, msg = validity(ok, pressure=float(units.kpa_to_mpa(80.0)))
    assert region == "unverified" and "P/mu" in msg
    region, msg = validity(tube.make_params(alpha_deg=(40.0, -40.0), wall=10.0))
    assert region == "unverified" and "wall/Ri" in msg and "1.57" in msg
    region, msg = validity(tube.make_params(alpha_deg=(40.0,)))
    assert region == "unverified" and "symmetric" in msg
    region, msg = validity(tube.make_params(alpha_deg=(85.0, -85.0)))
    assert region == "unverified" and "|alpha| = 85" in msg
