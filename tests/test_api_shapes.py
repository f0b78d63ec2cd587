"""Shapes at the eager user-unit API: refused at once with a ValueError naming the field and the value.

Three reported holes, and their relatives in the other models:

* an empty (or nested) ``alpha_deg`` was accepted by ``make_params`` and refused only later;
* ``bending.bend_segment`` with pressure and length arrays that do not broadcast ran every solve and then
  failed with JAX's "mul got incompatible shapes";
* ``textile.state`` (and ``bending.state``) with a list of pressures failed with a JAX shape error, where
  ``tube.state`` says the pressure "must be a single number".

Every refusal is checked to come before any solve: the jitted solve entry points of the three modules
are replaced by a function that fails the test, and the refusal must come within a second. The positive
tests show that valid input of the same kinds still works and gives physically sensible values.
"""

import math
import time

import jax.numpy as jnp
import numpy as np
import pytest

import softjax.bending.api as bending_api
import softjax.textile.api as textile_api
import softjax.tube.api as tube_api
from softjax import bending, textile, tube
from softjax.materials import HGO

T2 = tube.make_params()  # +-40 deg
B2 = bending.make_params()  # +-5 deg
X = textile.make_params()  # 20 mm wide, 110 mm long

# the jitted programs every eager solve goes through: a refusal must come before any of them
SOLVE_ENTRY_POINTS = [
    (tube_api, "_RAMP_JIT"),
    (bending_api, "_LIMIT_JIT"), (bending_api, "_SOLVE_JIT"), (bending_api, "_BOUNDS_JIT"),
    (bending_api, "solve_batch"), (bending_api, "_p_of_k_many"),
    (textile_api, "_solve_full_jit"),
]

ANGLES = r"must be a 1-D array \(or sequence\) of one or more fibre angles, one per family, each in "
DEG = ANGLES + r"\[-90, 90\] deg; got "
RAD = ANGLES + r"\[-1.5708, 1.5708\] rad; got "
SINGLE = r"must be a single number \(kPa\), not a list or array; got "
BROADCAST = r"do not broadcast to one shape; they must"

CASES = [
    # id, call, message (regex; names the field and the offending value or shape)
    # 1. fibre angles: empty, nested, in make_params and in hand-built params
    ("tube-alpha-empty-tuple", lambda: tube.make_params(alpha_deg=()),
     r"^alpha_deg " + DEG + r"\(\) \(shape \(0,\): no fibre family\)$"),
    ("tube-alpha-empty-list", lambda: tube.make_params(alpha_deg=[]),
     r"^alpha_deg " + DEG + r"\[\] \(shape \(0,\): no fibre family\)$"),
    ("tube-alpha-empty-array", lambda: tube.make_params(alpha_deg=np.array([])),
     r"^alpha_deg " + DEG + r"array\(\[\], dtype=float64\) \(shape \(0,\): no fibre family\)$"),
    ("tube-alpha-nested", lambda: tube.make_params(alpha_deg=[[40.0, -40.0]]),
     r"^alpha_deg " + DEG + r"\[\[40.0, -40.0\]\] \(shape \(1, 2\)\)$"),
    ("tube-params-alpha-empty", lambda: tube.validate_params(T2._replace(alpha=jnp.zeros((0,)))),
     r"^params.alpha " + RAD + r"Array\(\[\], shape=\(0,\), dtype=float64\) "
     r"\(shape \(0,\): no fibre family\)$"),
    ("tube-state-alpha-empty", lambda: tube.state(T2._replace(alpha=jnp.zeros((0,))), 20.0),
     r"^params.alpha " + RAD + r".*no fibre family"),
    ("bending-alpha-empty", lambda: bending.make_params(alpha_deg=()),
     r"^alpha_deg " + DEG + r"\(\) \(shape \(0,\): no fibre family\)$"),
    ("bending-alpha-nested", lambda: bending.make_params(alpha_deg=[[5.0, -5.0]]),
     r"^alpha_deg " + DEG + r"\[\[5.0, -5.0\]\] \(shape \(1, 2\)\)$"),
    ("bending-params-alpha-empty", lambda: bending.validate_params(B2._replace(alpha=jnp.zeros((0,)))),
     r"^params.alpha " + RAD + r".*no fibre family"),
    ("bending-state-alpha-empty", lambda: bending.state(B2._replace(alpha=jnp.zeros((0,))), 20.0),
     r"^params.alpha " + RAD + r".*no fibre family"),
    # the textile's angles are one stiff direction per layer: one number each
    ("textile-top-stiff-empty", lambda: textile.make_params(top_stiff=()),
     r"^top_stiff must be a single number \(deg\), not a list or array; got \(\)"),
    ("textile-bottom-stiff-list", lambda: textile.make_params(bottom_stiff=[80.0, 90.0]),
     r"^bottom_stiff must be a single number \(deg\), not a list or array; got \[80.0, 90.0\]"),
    ("textile-custom-hgo-list",
     lambda: textile.make_params(top=HGO([0.64, 0.7], 0.12, 0.52), top_stiff="course"),
     r"^top.C must be a single number \(MPa\), not a list or array; got \[0.64, 0.7\]"),
    ("textile-params-alpha-list",
     lambda: textile.validate_params(X._replace(top_alpha=jnp.array([0.0, 0.1]))),
     r"^params.top_alpha must be a single number \(rad\), not a list or array"),
    # 2. pressure and length (or angle and length) arrays that do not broadcast
    ("bend-segment", lambda: bending.bend_segment(B2, [10, 20, 30], [10, 20]),
     r"^pressure_kpa \(shape \(3,\)\) and length_mm \(shape \(2,\)\) " + BROADCAST),
    ("bend-angle", lambda: bending.bend_angle_deg(B2, [10, 20, 30], [10, 20]),
     r"^pressure_kpa \(shape \(3,\)\) and length_mm \(shape \(2,\)\) " + BROADCAST),
    ("bend-angle-2d", lambda: bending.bend_angle_deg(B2, np.ones((2, 3)), np.ones((3, 2))),
     r"^pressure_kpa \(shape \(2, 3\)\) and length_mm \(shape \(3, 2\)\) " + BROADCAST),
    ("pressure-for-bend", lambda: bending.pressure_for_bend_kpa(B2, [10, 20, 30], [10, 20]),
     r"^angle_deg \(shape \(3,\)\) and length_mm \(shape \(2,\)\) " + BROADCAST),
    # 3. one pressure for the eager state of every model, the tube's wording
    ("tube-state-list", lambda: tube.state(T2, [10, 20]), r"^pressure_kpa " + SINGLE + r"\[10, 20\]"),
    ("tube-state-one-element-list", lambda: tube.state(T2, [20.0]), r"^pressure_kpa " + SINGLE + r"\[20.0\]"),
    ("tube-state-array", lambda: tube.state(T2, np.array([10.0, 20.0])),
     r"^pressure_kpa " + SINGLE + r"array\(\[10., 20.\]\)"),
    ("tube-constraint-list", lambda: tube.state(T2, 10.0, opts=tube.Options(mode="blocked_extension"),
                                                constraint=[1.0]),
     r"^constraint must be a single number, not a list or array; got \[1.0\]"),
    ("bending-state-list", lambda: bending.state(B2, [10, 20]), r"^pressure_kpa " + SINGLE + r"\[10, 20\]"),
    ("bending-state-array", lambda: bending.state(B2, np.array([10.0])),
     r"^pressure_kpa " + SINGLE + r"array\(\[10.\]\)"),
    ("textile-state-list", lambda: textile.state(X, [10, 20]), r"^pressure_kpa " + SINGLE + r"\[10, 20\]"),
    ("textile-state-array", lambda: textile.state(X, jnp.array([10.0, 20.0])),
     r"^pressure_kpa " + SINGLE + r"Array\(\[10., 20.\]"),
]


@pytest.fixture
def no_solves(monkeypatch):
    """Replace every solve entry point by a function that fails the test."""
    def reached(*args, **kwargs):
        raise AssertionError("a solve was started before the bad input was refused")

    for module, name in SOLVE_ENTRY_POINTS:
        monkeypatch.setattr(module, name, reached)


@pytest.mark.parametrize("call, message", [c[1:] for c in CASES], ids=[c[0] for c in CASES])
def test_bad_shape_is_refused_at_once_naming_the_field(no_solves, call, message):
    t0 = time.perf_counter()
    with pytest.raises(ValueError, match=message) as e:
        call()
    assert time.perf_counter() - t0 < 1.0  # no compilation, no solve
    assert type(e.value) is ValueError  # not JAX's TypeError ("... got incompatible shapes")


# ------------------------------------------------------------------------------------------------
# valid input of the same kinds still works
# ------------------------------------------------------------------------------------------------


def test_tube_fibre_angles_and_a_single_pressure():
    one = tube.make_params(alpha_deg=30.0)  # one number is one family
    np.testing.assert_allclose(one.alpha, [math.radians(30.0)], rtol=1e-15)
    assert tube.make_params(alpha_deg=[30.0]).alpha.shape == (1,)
    assert tube.make_params(alpha_deg=(40.0, -40.0, 10.0)).alpha.shape == (3,)  # any number of families
    assert tube.validate_params(T2) is T2
    results = [tube.state(T2, p) for p in (20.0, 20, np.float64(20.0), np.array(20.0), jnp.asarray(20.0))]
    r = results[0]
    # +-40 deg from the hoop: the tube expands and shortens slightly, no twist (symmetric families)
    assert r.ok and r.pressure_kpa == 20.0 and r.ro_over_Ro > 1.0 and abs(r.tau_deg_per_mm) < 1e-12
    assert 0.9 < r.lambda_z < 1.0
    for other in results[1:]:
        assert other.lambda_z == r.lambda_z and other.ro_mm == r.ro_mm


def test_bending_fibre_angles_and_state():
    one = bending.make_params(alpha_deg=5.0)
    np.testing.assert_allclose(one.alpha, [math.radians(5.0)], rtol=1e-15)
    assert bending.validate_params(B2) is B2
    r = bending.state(B2, 20.0)
    assert r.ok and r.kappa_deg_per_mm > 0.0 and 0.0 < r.min_stretch < 1.0  # bends; the limited side shortens
    assert bending.state(B2, np.float64(20.0)).kappa_rad_per_mm == r.kappa_rad_per_mm


P_KPA = [10.0, 20.0, 30.0]
L_MM = [[10.0], [25.0]]  # (2, 1) with (3,): a (2, 3) table


def test_bend_segment_broadcasts_and_equals_the_scalar_calls():
    seg = bending.bend_segment(B2, P_KPA, L_MM)
    assert all(np.shape(x) == (2, 3) for x in seg)
    for i, L in enumerate(np.ravel(L_MM)):
        for j, P in enumerate(P_KPA):
            one = bending.bend_segment(B2, P, L)
            for field in ("angle_deg", "top_mm", "bottom_mm"):
                np.testing.assert_allclose(getattr(seg, field)[i, j], getattr(one, field), rtol=1e-12,
                                           atol=1e-12, err_msg=f"{field} at P = {P} kPa, L = {L} mm")
    angle = np.asarray(seg.angle_deg)
    assert (angle > 0).all() and (np.diff(angle, axis=1) > 0).all()  # bends more at higher pressure
    np.testing.assert_allclose(angle[1] / angle[0], 2.5, rtol=1e-12)  # psi = kappa l0
    assert (np.asarray(seg.top_mm) > np.asarray(L_MM)).all()  # the extensible top line lengthens
    assert (np.asarray(seg.bottom_mm) < np.asarray(seg.top_mm)).all()


def test_bend_angle_and_its_inverse_broadcast():
    angle = bending.bend_angle_deg(B2, P_KPA, L_MM)
    np.testing.assert_allclose(angle, bending.bend_segment(B2, P_KPA, L_MM).angle_deg, rtol=1e-14)
    back = bending.pressure_for_bend_kpa(B2, angle, L_MM)  # (2, 3) with (2, 1)
    assert np.shape(back) == (2, 3)
    np.testing.assert_allclose(back, np.broadcast_to(P_KPA, (2, 3)), rtol=1e-9)


def test_textile_stiff_angle_and_a_single_pressure():
    p = textile.make_params(top_stiff=10.0)
    np.testing.assert_allclose(float(p.top_alpha), math.radians(10.0), rtol=1e-15)
    assert textile.validate_params(X) is X
    r = textile.state(X, 50.0)
    # below P_crit (137 kPa): the hoop pressure is the one asked, the actuator bends and expands
    assert r.ok and r.p_hoop_kpa == pytest.approx(50.0, rel=1e-9) and r.psi_deg > 0.0 and r.ri_over_Ri > 1.0
    assert textile.state(X, np.float64(50.0)).psi_deg == r.psi_deg
