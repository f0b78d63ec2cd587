"""FElupe cross-check of the textile actuator that bends and twists (softjax.fe.textile_fe); the FE tests run
only with the ``fe`` extra.

A coarse mesh (16 x 24 x 1 elements, 2742 dof) of the glove-width actuator at 40 and 120 kPa, the knits'
wale along the axis and at +-10 deg: no twist by symmetry at 0, the twist flipped and the bend kept by the
mirror image, the bend towards the bottom, and both against the analytical model (docs/physics.md
section 4.7). The tolerances come from validation/fe_textile_study.py (see ``BEND_TOL``, ``TWIST_RANGE``).
"""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest

import softjax  # noqa: F401
from softjax import textile as tx
from softjax.core import units
from softjax.fe.textile_fe import TextileFEOptions, build_mesh, stiff_angles

W_GLOVE = 11.019  # designs/glove.toml
P_KPA = np.array([40.0, 120.0])
COARSE = TextileFEOptions(n_around=16, n_along=24, n_thick=1, substeps=1)

# The FE bend per length against the analytical "hoop" one (the source's definition). The mesh study
# (validation/fe_textile_study.py, theta = 10 deg) puts this coarse mesh's bend 2.4 % below the
# mesh-converged FE value at 100 kPa (4.3 % at 200 kPa; Richardson extrapolation of the two finest
# meshes, second-order convergence observed), and its sweep puts the FE bend 3-5 % below the analytical
# one between 40 and 120 kPa at theta = 0 and 10 deg: the analytical family is a restricted (Ritz)
# kinematic family of a membrane wall. Together the coarse FE lies 4.5-6.5 % below the analytical bend
# here; 10 % keeps room for the solver tolerance and catches a drift of either side. The FE bends
# 15-30 % more than the "energy" definition predicts (tested as well: the FE does not resemble it).
BEND_TOL = 0.10
# The twist per length: the FE's section is free to warp and twists 13-14 % more than the analytical
# family at theta = 10 deg up to 140 kPa (the coarse mesh 1 % less than the converged FE).
TWIST_RANGE = (1.0, 1.25)


def _params(theta, **kw):
    kw.setdefault("width", W_GLOVE)
    return tx.make_params(length=40.0, top_wale_angle=theta, bottom_wale_angle=theta, **kw)


@pytest.fixture(scope="module")
def fe():
    pytest.importorskip("felupe")
    pytest.importorskip("tensortrax")  # felupe.constitution.jax needs it (felupe[autodiff])
    warnings.filterwarnings("ignore", message="Error writing persistent compilation cache")
    from softjax.fe import textile_fe

    return textile_fe


@pytest.fixture(scope="module")
def ramps(fe):
    p = np.asarray(units.kpa_to_mpa(P_KPA))
    return {theta: fe.solve_textile_ramp(_params(theta), p, COARSE) for theta in (0.0, 10.0, -10.0)}


@pytest.fixture(scope="module")
def analytical():
    out = {}
    for definition in ("hoop", "energy"):
        for theta in (0.0, 10.0):
            st, _ = tx.ramp(_params(theta), np.asarray(units.kpa_to_mpa(P_KPA)),
                            opts=tx.Options(definition=definition))
            assert np.all(np.asarray(st.ok))
            out[(definition, theta)] = st
    return out


def test_mesh_is_closed_and_follows_the_layout():
    p = _params(10.0)
    mesh = build_mesh(p, COARSE)
    Ri = W_GLOVE / math.pi
    assert mesh.length == pytest.approx(12.0 * Ri)
    assert np.bincount(mesh.layer).tolist() == [16 * 24 // 2, 16 * 24 // 2, 64]  # bottom, top, cap
    # the bottom textile covers x > 0 (Theta in [-pi/2, pi/2)), the wall's sections lie at Z_j
    cen = mesh.points[mesh.cells].mean(axis=1)
    wall = mesh.layer < 2
    assert np.all((cen[wall, 0] > 0) == (mesh.layer[wall] == 0))
    np.testing.assert_allclose(mesh.points[mesh.sections, 2], mesh.z[:, None] * np.ones((1, 32)), atol=1e-12)
    np.testing.assert_allclose(np.hypot(*mesh.points[mesh.inner].T[:2]), Ri, rtol=1e-12)
    # every node is used, the wall and the cap share the wall's end nodes
    assert np.unique(mesh.cells).size == len(mesh.points)
    end = mesh.sections[-1]
    assert np.all(np.isin(end, mesh.cells[mesh.layer == 2]))
    # the stiff directions of softjax's convention: bottom 90 - theta, top -theta from the hoop direction
    b, t = stiff_angles(p)
    assert (math.degrees(b), math.degrees(t)) == pytest.approx((80.0, -10.0))


def test_bad_input_is_refused(fe):
    p = _params(0.0)
    with pytest.raises(ValueError, match="n_around"):
        fe.solve_textile_ramp(p, [0.01], COARSE._replace(n_around=18))
    with pytest.raises(ValueError, match="ascending"):
        fe.solve_textile_ramp(p, [0.02, 0.01], COARSE)
    with pytest.raises(ValueError, match="measure"):
        fe.solve_textile_ramp(p, [0.01], COARSE._replace(measure=(0.5, 0.52)))


def test_wale_along_the_axis_bends_towards_the_bottom_without_twist(ramps):
    r = ramps[0.0]
    assert r.converged.all() and not r.stopped and r.p_last == pytest.approx(0.12)
    assert np.all(r.bend_per_L > 0) and r.bend_per_L[1] > 3 * r.bend_per_L[0]  # towards the stiffer bottom
    # the mesh and the layout are mirror-symmetric about the bending plane: no twist, to round-off
    assert np.all(np.abs(r.twist_per_L) < 1e-9 * np.abs(r.bend_per_L))
    assert np.all(r.ri_over_Ri > 1) and np.all(r.stretch > 1)
    # the middle is uniform: the window's two halves agree
    assert np.all(np.abs(r.bend_spread) < 1e-3 * r.bend_per_L)


def test_mirrored_knits_flip_the_twist_and_keep_the_bend(ramps):
    plus, minus = ramps[10.0], ramps[-10.0]
    assert plus.converged.all() and minus.converged.all()
    assert np.all(plus.twist_per_L > 0)  # the top's course fibres at -10 deg win: right-handed
    np.testing.assert_allclose(minus.twist_per_L, -plus.twist_per_L, rtol=1e-7)
    np.testing.assert_allclose(minus.tau, -plus.tau, rtol=1e-7)
    for f in ("bend_per_L", "ri_over_Ri", "stretch", "v_ratio"):
        np.testing.assert_allclose(getattr(minus, f), getattr(plus, f), rtol=1e-7, err_msg=f)
    # turning the knits lowers the bend a little (the analytical model: by 3-8 % here)
    assert np.all(plus.bend_per_L < ramps[0.0].bend_per_L)
    assert np.all(plus.bend_per_L > 0.85 * ramps[0.0].bend_per_L)


def test_fe_agrees_with_the_analytical_bend_and_twist(ramps, analytical):
    for theta in (0.0, 10.0):
        r = ramps[theta]
        hoop, energy = analytical[("hoop", theta)], analytical[("energy", theta)]
        ratio = r.bend_per_L / np.asarray(hoop.psi_per_L)
        assert np.all(np.abs(ratio - 1) < BEND_TOL), (theta, ratio)
        assert np.all(r.bend_per_L > 1.1 * np.asarray(energy.psi_per_L))  # nowhere near "energy"
        np.testing.assert_allclose(r.ri_over_Ri, np.asarray(hoop.ri_over_Ri), rtol=0.03)  # FE 1-2.5 % more
    r, hoop = ramps[10.0], analytical[("hoop", 10.0)]
    twist = r.twist_per_L / np.asarray(hoop.twist_per_L)  # same sign, same size
    assert np.all((twist > TWIST_RANGE[0]) & (twist < TWIST_RANGE[1])), twist
    np.testing.assert_allclose(r.tau, r.twist_per_L / r.stretch, rtol=1e-12)


def test_one_stiff_family_twists_as_the_tube_convention(fe):
    """Both halves of one knit with its stiff direction at +30 deg from the hoop direction: a uniform tube
    with one fibre family, which twists left-handed (tau < 0, docs/physics.md conventions) and does not
    bend; the analytical model (the same single family) twists the same way by about as much."""
    p = tx.make_params(width=W_GLOVE, length=40.0, top="top", bottom="top", top_stiff=30.0, bottom_stiff=30.0)
    P = np.asarray(units.kpa_to_mpa(P_KPA))  # the shapes of the other analytical ramps: no new compile
    r = fe.solve_textile_ramp(p, P, COARSE)
    st, _ = tx.ramp(p, P, opts=tx.Options(definition="hoop"))
    assert r.converged.all() and np.all(np.asarray(st.ok))
    assert np.all(np.asarray(st.twist_per_L) < 0) and np.all(r.twist_per_L < 0)
    assert np.all(np.abs(r.bend_per_L) < 1e-9 * np.abs(r.twist_per_L))
    np.testing.assert_allclose(r.twist_per_L / np.asarray(st.twist_per_L), 1.0, atol=0.15)
