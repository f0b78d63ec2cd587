"""The untwisted textile system, ``Options(twist=False)`` (5 unknowns, t held at 0, the twist equation
dropped, the gradient written out by hand): where the twist is 0 by symmetry (every stiff direction and
wale on the axes) it gives the states of the 6-unknown solve (every field to 1e-10 relative, every flag
equal), the same implicit derivatives (and they match central differences); on a layout that twists its
states are flagged not admissible, its limit point is not found, and the eager functions refuse it."""

import functools
import math

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from softjax import textile as tx
from softjax.textile import model

FAST, FULL = tx.Options(twist=False), tx.Options()
ramp_jit = jax.jit(tx.ramp, static_argnames="opts")
solve_jit = jax.jit(tx.solve, static_argnames="opts")
LAYOUTS = {  # every one on the axes: no shear coupling, the twist exactly 0
    "w20": dict(width=20.0),
    "glove": dict(width=11.019, length=28.0),
    "wales at 90": dict(width=15.0, top_wale_angle=90.0, bottom_wale_angle=-90.0),
}
PRESSURES = jnp.array([0.0, 0.03, 0.08, 0.12, 0.2, 0.3])  # MPa: some above P_crit (flagged, equal too)


def _assert_states_equal(a, b, what):
    for f in a._fields:
        x, y = np.asarray(getattr(a, f)), np.asarray(getattr(b, f))
        assert x.shape == y.shape, (what, f)
        if x.dtype.kind in "bi":
            np.testing.assert_array_equal(x, y, err_msg=f"{what}: {f}")
        elif f == "residual_norm":  # round-off of two different (equally converged) residuals
            assert np.all((x <= 1e-10) == (y <= 1e-10)), (what, f)
        else:
            np.testing.assert_allclose(y, x, rtol=1e-10, atol=1e-14, err_msg=f"{what}: {f}")


@pytest.mark.parametrize("definition", ["hoop", "energy"])
@pytest.mark.parametrize("layout", list(LAYOUTS))
def test_untwisted_system_gives_the_twisting_solve_states(layout, definition):
    params = tx.make_params(**LAYOUTS[layout])
    assert bool(tx.untwisted_layout(params))
    full, lp_full = ramp_jit(params, PRESSURES, opts=FULL._replace(definition=definition))
    fast, lp_fast = ramp_jit(params, PRESSURES, opts=FAST._replace(definition=definition))
    assert int(jnp.sum(full.ok)) >= 3  # the comparison covers solved states, not only flagged ones
    assert np.all(np.asarray(full.t) == 0.0) and np.all(np.asarray(fast.t) == 0.0)
    _assert_states_equal(full, fast, f"{layout} {definition}")
    assert fast.y.shape == full.y.shape == (PRESSURES.shape[0], 6)
    assert bool(lp_full.found) == bool(lp_fast.found)
    for f in ("control", "load", "y"):
        np.testing.assert_allclose(getattr(lp_fast, f), getattr(lp_full, f), rtol=1e-10, atol=1e-14)


def test_untwisted_path_warm_start_and_width_solve():
    params = tx.make_params(width=11.019, length=28.0)
    vpath = jax.jit(tx.volume_path, static_argnames="opts")
    v = jnp.array([1.0, 1.5, 3.0, 4.5])
    _assert_states_equal(vpath(params, v, opts=FULL), vpath(params, v, opts=FAST), "volume_path")
    y6 = solve_jit(params, 0.1, opts=FULL).y
    for y0 in (y6, model.untwisted_unknowns(y6)):  # a (6,) or an untwisted (5,) warm start
        _assert_states_equal(solve_jit(params, 0.12, y0=y0, opts=FULL),
                             solve_jit(params, 0.12, y0=y0, opts=FAST), "solve y0")
    width = jax.jit(tx.solve_width, static_argnames="opts")
    p0 = params._replace(W=jnp.asarray(10.8))
    a = width(p0, 0.24, math.radians(2.0), y0=y6 * (1 + 1e-3), opts=FULL)
    b = width(p0, 0.24, math.radians(2.0), y0=y6 * (1 + 1e-3), opts=FAST)
    np.testing.assert_allclose(float(b.W), float(a.W), rtol=1e-10)
    _assert_states_equal(a.state, b.state, "solve_width")


def test_hand_kernel_matches_the_automatic_derivatives():
    # random shapes; the hand gradient, hoop pressure and twist stiffness against jax.grad / jacfwd of
    # the general model at t = 0 (with a shear coupling too: the (c, a, b, k) entries at t = 0 still agree)
    rng = np.random.default_rng(3)
    layouts = [tx.make_params(width=w) for w in (9.0, 24.0)] + [
        tx.make_params(width=14.0, top_wale_angle=20.0, bottom_wale_angle=-35.0)]
    for params in layouts:
        coupled = not bool(tx.untwisted_layout(params))
        for _ in range(4):
            y5 = jnp.array([rng.uniform(0.0, 0.1), rng.uniform(1.0, 1.6), rng.uniform(1.0, 1.5),
                            rng.uniform(0.95, 1.05), rng.uniform(0.0, 3.0)])
            y6 = tx.unknowns(y5)
            full = model.stationarity(y6, params)
            np.testing.assert_allclose(model.stationarity(y5, params, twist=False), full[:4], rtol=1e-12,
                                       atol=1e-13)
            np.testing.assert_allclose(model._untwisted_hoop_pressure(y5[:4], params),
                                       tx.hoop_pressure(y6[:5], params), rtol=1e-12)
            for d in ("hoop", "energy"):
                r6 = tx.pressure_residual(y6, (params, 0.05), d)
                r5 = tx.pressure_residual(y5, (params, 0.05), d, twist=False)
                np.testing.assert_allclose(r5, np.delete(np.asarray(r6), 4), rtol=1e-12, atol=1e-13)
            if coupled:
                continue
            assert float(full[4]) == 0.0  # t = 0 solves the twist equation exactly
            H = jax.jacfwd(lambda q, y6=y6, params=params: model.stationarity(
                jnp.concatenate([q, y6[5:]]), params))(y6[:5])
            np.testing.assert_array_equal(np.asarray(H)[4, :4], 0.0)
            np.testing.assert_array_equal(np.asarray(H)[:4, 4], 0.0)
            np.testing.assert_allclose(model._untwisted_twist_stiffness(y5[:4], params), H[4, 4], rtol=1e-12)
            e_full, e_fast = model.stability(y6, params), model.stability(y5, params, twist=False)
            assert [bool(e) for e in e_full[:2]] == [bool(e) for e in e_fast[:2]]
            np.testing.assert_allclose(e_fast[2:], e_full[2:], rtol=1e-10, atol=1e-12)


def _outputs(s):
    return jnp.stack([s.psi_per_L, s.ri_over_Ri, s.p_energy, s.v_ratio, s.ok.astype(float)])


@functools.partial(jax.jit, static_argnames="opts")
def _f(x, opts):
    """Outputs of the state at (W, L, P) = x, solved from the volume path (no y0), as the maps do."""
    params = tx.make_params()._replace(W=x[0], L=x[1])
    return _outputs(tx.solve(params, x[2], opts=opts))


_jac = jax.jit(jax.jacfwd(_f), static_argnames="opts")


@pytest.mark.parametrize("definition", ["hoop"])  # the energy definition's states: the test above
def test_derivatives_equal_and_match_central_differences(definition):
    x = jnp.array([20.0, 110.0, 0.08])
    full, fast = FULL._replace(definition=definition), FAST._replace(definition=definition)
    assert float(_f(x, fast)[4]) == 1.0
    J_full, J_fast = np.asarray(_jac(x, full)), np.asarray(_jac(x, fast))
    np.testing.assert_allclose(J_fast[:4], J_full[:4], rtol=1e-9, atol=1e-14)
    base = np.asarray(_f(x, fast))
    for i, h in enumerate((1e-4, 1e-3, 1e-7)):  # W, L (mm), P (MPa)
        e = jnp.zeros(3).at[i].set(h)
        fd = (np.asarray(_f(x + e, fast)) - np.asarray(_f(x - e, fast))) / (2 * h)
        el, el_fd = J_fast[:4, i] * float(x[i]) / base[:4], fd[:4] * float(x[i]) / base[:4]
        np.testing.assert_allclose(el, el_fd, rtol=0, atol=1e-6, err_msg=f"{definition}: d/dx{i}")


def test_a_layout_that_twists_is_flagged_and_refused():
    params = tx.make_params(width=11.019, length=28.0, top_wale_angle=10.0, bottom_wale_angle=10.0)
    assert not bool(tx.untwisted_layout(params))
    states, lp = ramp_jit(params, PRESSURES[:3], opts=FAST)
    assert not np.any(np.asarray(states.ok)) and not np.any(np.asarray(states.admissible))
    assert not bool(lp.found) and math.isnan(float(lp.load))
    with pytest.raises(ValueError, match="twist"):
        tx.state(params, 50.0, opts=FAST)
    with pytest.raises(ValueError, match="twist"):
        tx.critical_pressure_kpa(params, opts=FAST)
    # the twisting solve of the same layout is fine, and twists
    r = tx.state(params, 50.0, opts=FULL)
    assert r.ok and r.twist_deg != 0.0
    # a stiff direction off the axes couples too
    assert not bool(tx.untwisted_layout(tx.make_params(top_stiff=30.0)))


def test_twist_option_default_and_validation():
    assert tx.Options().twist is True  # the default solves for the twist: right for every layout
    hash(FAST)
    with pytest.raises(ValueError, match="twist"):
        tx.state(tx.make_params(), 10.0, opts=tx.Options(twist="no"))
    with pytest.raises(ValueError, match="untwisted unknowns"):
        tx.pressure_residual(jnp.array(tx.REFERENCE), (tx.make_params(), 0.0), twist=False)
    r = tx.state(tx.make_params(), 40.0, opts=FAST)
    assert r.ok and r.twist_deg == 0.0
    assert r.psi_deg == pytest.approx(tx.state(tx.make_params(), 40.0, opts=FULL).psi_deg, rel=1e-10)
