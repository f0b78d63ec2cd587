"""Tube limit points and admissibility (docs/physics.md section 2): found by a displacement-like path,
flagged in batched code, raised in the eager API; states beyond the searched range; eager-API input
validation."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from softjax import tube
from softjax.core.errors import InadmissibleError, LimitPointError
from softjax.tube.model import residual_function, scaled

KPA = 1e-3
ONE = tube.make_params((30.0,), elastomer="Dragon Skin 10")  # soft single family, thesis geometry
SYM = tube.make_params((40.0, -40.0), elastomer="Dragon Skin 10")
SOLVE = jax.jit(tube.solve, static_argnames=("opts",))


def RAMP(params, pressures):
    """tube.ramp through the compiled program the eager state() uses (called exactly as it calls it)."""
    return tube.api._RAMP_JIT(params, pressures, opts=tube.Options(), constraint=None)


@pytest.fixture(scope="module")
def single():
    pressures = jnp.linspace(10.0, 80.0, 8) * KPA
    states, lp = RAMP(ONE, pressures)
    return pressures, states, lp


def test_single_family_limit_point(single):
    pressures, states, lp = single
    p_max = float(lp.load) / KPA
    print(f"single 30 deg family, Dragon Skin 10: P_max = {p_max:.3f} kPa at ri = "
          f"{float(lp.control):.3f} mm, lambda_z = {float(lp.y[0]):.4f}, tau = {float(lp.y[2]):.5f} rad/mm")
    assert bool(lp.found) and 0.0 < p_max < 80.0
    lam, ri, tau, P = lp.y
    np.testing.assert_allclose(ri, lp.control, rtol=1e-14)
    # the limit is an equilibrium whose pressure-controlled Jacobian is singular (a fold)
    res = residual_function("free", "pressure")

    def cond(lam, ri, tau, P):
        v = scaled(lam, ri, tau, P, ONE)
        sv = jnp.linalg.svd(jax.jacfwd(res)(v[:3], (ONE, v)), compute_uv=False)
        return jnp.max(jnp.abs(res(v[:3], (ONE, v)))), sv[-1] / sv[0]

    cond = jax.jit(cond)
    r, c_lim = cond(lam, ri, tau, P)
    _, c_20 = cond(states.lambda_z[1], states.ri[1], states.tau[1], pressures[1])
    print(f"smallest/largest singular value of the Jacobian: {float(c_lim):.2e} at the limit, "
          f"{float(c_20):.2e} at 20 kPa")
    assert float(r) < 1e-9
    assert float(c_lim) < 1e-7 and float(c_20) > 1e3 * float(c_lim)


def test_states_above_limit_are_flagged_never_numbers(single):
    pressures, states, lp = single
    below = np.asarray(pressures) <= float(lp.load)
    assert below.sum() >= 2 and (~below).sum() >= 2
    assert np.all(np.asarray(states.ok) == below)
    assert np.all(np.asarray(states.converged & states.stable & states.admissible)[below])
    # single solves asked above the limit, given the limit, come back flagged too
    s = SOLVE(ONE, 60 * KPA, limit=lp)
    assert not bool(s.ok)
    assert bool(SOLVE(ONE, 20 * KPA, limit=lp).ok)


def test_far_branch_state_is_unstable(single):
    _, _, lp = single
    # a state past the maximum (ri beyond the limit) at a pressure just below P_max: an
    # equilibrium, but not on the loaded branch (Hessian of the potential not positive definite)
    lam, ri, tau, P = lp.y
    guess = jnp.array([lam * 1.02, 1.08 * ri / ONE.Ri, tau * ONE.Ri * 1.01])
    s = SOLVE(ONE, 0.999 * lp.load, y0=guess)
    assert bool(s.converged) and float(s.ri) > float(lp.control)
    assert bool(s.admissible) and not bool(s.stable) and not bool(s.ok)  # flagged as unstable
    near = SOLVE(ONE, 0.999 * lp.load, y0=jnp.array([lam, 0.95 * ri / ONE.Ri, tau * ONE.Ri]))
    assert bool(near.converged) and float(near.ri) < float(lp.control) and bool(near.stable & near.ok)


def test_eager_state_raises_above_limit(single):
    _, _, lp = single
    ok = tube.state(ONE, 20.0)
    assert ok.converged and ok.stable and ok.admissible and ok.ok
    assert ok.tau_rad_per_mm < 0 and ok.lambda_z > 1.0 and ok.pressure_kpa == 20.0
    np.testing.assert_allclose(ok.tau_deg_per_mm, np.rad2deg(ok.tau_rad_per_mm), rtol=1e-14)
    np.testing.assert_allclose(ok.ro_over_Ro, ok.ro_mm / float(tube.reference_radii(ONE)[2]), rtol=1e-14)
    np.testing.assert_allclose(float(tube.reference_radii(ONE)[2]), 6.35 + 2.0 + 8.89e-4, rtol=1e-15)
    np.testing.assert_allclose(ok.limit_kpa, float(lp.load) / KPA, rtol=1e-12)
    assert all(isinstance(getattr(ok, f), bool) for f in ("converged", "stable", "admissible", "ok"))
    assert isinstance(ok.ri_mm, float) and isinstance(ok.iterations, int)
    with pytest.raises(LimitPointError, match=r"no equilibrium above P_max = 35\.\d+ kPa") as e:
        tube.state(ONE, 40.0)
    np.testing.assert_allclose(e.value.limit, float(lp.load) / KPA, rtol=1e-12)


def test_symmetric_tube_has_no_nearby_limit(single):
    _, _, lp_one = single
    pressures = jnp.linspace(10.0, 80.0, 8) * KPA
    states, lp = RAMP(SYM, pressures)
    assert bool(jnp.all(states.ok))
    print(f"+-40 deg: limit found {bool(lp.found)}, load {float(lp.load) / KPA:.1f} kPa")
    assert (not bool(lp.found)) or float(lp.load) > 5 * float(lp_one.load)


def test_states_beyond_the_searched_range_are_not_admissible():
    # +-alpha tubes with nearly axial fibres balloon: at 74-85 deg the pressure ramp to 80 kPa reaches
    # ri of 4-9 Ri, beyond the range the limit search covers (ri <= 4 Ri): such states are flagged
    pressures = jnp.linspace(10.0, 80.0, 8) * KPA
    P = np.asarray(pressures)
    n_beyond = 0
    for a in (74.0, 80.0, 85.0):
        p = tube.make_params((a, -a))
        st, lp = RAMP(p, pressures)
        ratio, conv = np.asarray(st.ri) / p.Ri, np.asarray(st.converged)
        adm, ok = np.asarray(st.admissible), np.asarray(st.ok)
        print(f"+-{a:g} deg: limit found {bool(lp.found)}, searched to {float(lp.load) / KPA:.2f} kPa; "
              f"ri/Ri {np.round(ratio, 2)}; ok {ok.astype(int)}")
        assert not bool(lp.found)  # no maximum up to ri = 4 Ri
        beyond = conv & (ratio > 4.0)
        n_beyond += beyond.sum()
        assert not np.any(adm[beyond]) and not np.any(ok[beyond])
        # converged states are admissible exactly when inside the searched range (in ri and in P)
        inside = (ratio <= 4.0) & (P <= float(lp.load)) & (np.asarray(st.lambda_z) > 0)
        np.testing.assert_array_equal(adm[conv], inside[conv])
        assert np.all(ratio[ok] <= 4.0) and np.all(P[ok] <= float(lp.load))
        assert ok[0] and ok[1]  # 10 and 20 kPa are ordinary states
    assert n_beyond >= 3


def test_eager_state_raises_for_inadmissible_and_inverted_states():
    ordinary = tube.state(SYM, 20.0)  # +-40 deg at 20 kPa
    assert ordinary.ok and ordinary.admissible and ordinary.lambda_z < 1.0
    with pytest.raises(InadmissibleError, match=r"ri = \d+\.?\d* mm lies beyond the range the limit search "
                                                r"covered \(ri <= 4 Ri = 25\.4 mm\)"):
        tube.state(tube.make_params((80.0, -80.0)), 50.0)
    # the inverted root of a single 5 deg family at 200 kPa (see test_tube): above its limit point
    with pytest.raises(LimitPointError, match=r"P_max = 100\.\d kPa") as e:
        tube.state(tube.make_params((5.0,)), 200.0)
    assert 100.0 < e.value.limit < 101.5


def test_eager_state_compiles_once_per_options():
    tube.state(ONE, 12.0)
    n = tube.api._RAMP_JIT._cache_size()
    for p_kpa in (17.0, 25.0):
        tube.state(ONE, p_kpa)
    tube.state(tube.make_params((35.0,)), 20.0)
    assert tube.api._RAMP_JIT._cache_size() == n


@pytest.mark.parametrize("args,kwargs,pattern", [
    ((-5.0,), {}, r"pressure_kpa = -5 kPa .*\[0, inf\)"),
    ((float("nan"),), {}, r"pressure_kpa = nan kPa .*\[0, inf\)"),
    ((float("inf"),), {}, r"pressure_kpa = inf kPa"),
    ((10.0,), {"opts": tube.Options(mode="blocked_extension")},
     r"constraint .*required.*blocked_extension.*\[0\.1, 10\]"),
    ((10.0,), {"opts": tube.Options(mode="blocked_twist")}, r"constraint .*required.*blocked_twist"),
    ((10.0,), {"opts": tube.Options(mode="blocked_extension"), "constraint": float("nan")},
     r"constraint = nan .*\[0\.1, 10\]"),
    ((10.0,), {"opts": tube.Options(mode="blocked_extension"), "constraint": -1.0},
     r"constraint = -1 .*\[0\.1, 10\]"),
    ((10.0,), {"opts": tube.Options(mode="blocked_twist"), "constraint": float("inf")},
     r"constraint = inf deg/mm"),
    ((10.0,), {"constraint": 1.0}, r"constraint = 1.0 given for mode 'free'"),
    ((10.0,), {"opts": tube.Options(mode="bent")}, r"opts.mode = 'bent' is not one of"),
    ((10.0,), {"n_ramp": 0}, r"n_ramp = 0 is outside the allowed range \[1, inf\)"),
    ((10.0,), {"n_ramp": 2.5}, r"n_ramp = 2.5 is outside"),
    ((10.0,), {"n_ramp": True}, r"n_ramp = True is outside"),
    (([10.0, 20.0],), {}, r"pressure_kpa must be a single number \(kPa\)"),
])
def test_eager_bad_input(args, kwargs, pattern):
    with pytest.raises(ValueError, match=pattern):
        tube.state(ONE, *args, **kwargs)


def test_eager_rejects_bad_params():
    with pytest.raises(ValueError, match=r"params.Ri = -1 .*\(0, inf\)"):
        tube.state(ONE._replace(Ri=-1.0), 10.0)
    with pytest.raises(ValueError, match=r"params.alpha = .*\[-1.5708, 1.5708\]"):
        tube.state(ONE._replace(alpha=jnp.array([2.0])), 10.0)
